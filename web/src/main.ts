// Wires the editor together and exposes the test hook.
import { Api } from "./api";
import { Help } from "./help";
import { OpenCloudDialog } from "./jobs";
import { PointerRouter } from "./input";
import { mountPanels } from "./panels";
import { PhotoSketch } from "./photosketch";
import { PlaneView } from "./planeview";
import { Viewport } from "./scene";
import { SelectionTool } from "./selection";
import { PhotoLines } from "./photolines";
import { PhotoRefine } from "./photorefine";
import { PhotosPanel } from "./shots";
import { ShotView } from "./shotview";
import { Timeline } from "./timeline";
import { Store } from "./store";
import { mountSunStudy } from "./sunstudy";
import { installTestHook } from "./testhook";
import { TextureBrush } from "./texturebrush";
import { installTextureTestHook } from "./texturehook";
import { TextureLayer } from "./texturelayer";
import { mountTexturing } from "./texturepanel";
import { Tools } from "./tools";
import { bindKeys, Editor, mountStatusBar, mountToolbar } from "./ui";

async function start(): Promise<Editor> {
  const api = new Api();
  const store = new Store(api);
  const container = document.getElementById("viewport")!;
  const viewport = new Viewport(container);
  const tools = new Tools(viewport, store);
  const planeView = new PlaneView(viewport, store, () => tools.tool === "select");
  const shotView = new ShotView(viewport, api);
  const photoSketch = new PhotoSketch(shotView, store);
  const photoLines = new PhotoLines(shotView, api);
  const photoRefine = new PhotoRefine(shotView, viewport, store, () => photoSketch.state.active);
  photoSketch.onChange(() => photoRefine.draw());
  const textures = new TextureLayer(viewport, api, (text) => store.status(text, "error"));
  const brush = new TextureBrush({ viewport, store, shotView, tools, photoSketch });
  const selection = new SelectionTool(viewport, store, () => tools.tool === "select", () => planeView.plane?.id ?? null);

  // order matters: a handle drag beats a tool click, which beats selecting
  const router = new PointerRouter(container);
  router.add(brush); // only while brushing, and only presses on the textured polygon it paints
  router.add(photoSketch);
  router.add(photoRefine); // only a press on a handle of the selected polygon in the shot view
  router.add(planeView);
  router.add(tools);
  router.add(selection);

  const side = document.getElementById("side")!;
  const timelineSection = document.getElementById("timeline") ??
    side.appendChild(Object.assign(document.createElement("section"), { id: "timeline" }));
  timelineSection.setAttribute("aria-label", "Timeline");
  const timeline = new Timeline(api, timelineSection);
  mountSunStudy(viewport, side);

  /** Show the server's current project: its cloud's frame, its model, its cloud. */
  const load = async () => {
    const cloud = await api.cloud();
    // the cloud's offset becomes the scene origin, so cloud and model share one float32 frame
    if (cloud.points && cloud.offset) viewport.origin.set(...cloud.offset);
    await store.load();
    await viewport.loadCloud(api, cloud);
    await viewport.rendered();
  };
  let photos: PhotosPanel | null = null;
  /** Open another project (a finished reconstruction) and show it from scratch. */
  const openProject = async (name: string) => {
    const model = await api.openProject(name);
    await photos?.reload(); // the other project's shots, or no panel
    textures.reset();
    await texturing.reload();
    if (planeView.active) planeView.exit();
    tools.use("select");
    viewport.reset();
    await load();
    await timeline.reset();
    store.status(`opened ${name}: ${model.polygons.length} polygons`);
  };
  const openCloud = new OpenCloudDialog(api, store, openProject);

  const editor: Editor = { store, viewport, planeView, tools, help: new Help(container), openCloud, timeline, shotView, photoSketch };
  mountToolbar(editor);
  mountStatusBar(store, planeView);
  store.onModel(() => textures.setModel(store.model!));
  const texturing = mountTexturing(store, textures, brush, side);
  mountPanels(editor, texturing.properties);
  installTextureTestHook(textures, brush, viewport);
  bindKeys(editor);
  store.onModel(() => viewport.setModel(store.model!));
  store.onModel(() => void timeline.refresh());

  await load();
  photos = new PhotosPanel(editor, side, photoLines);
  await photos.reload();
  container.append(Object.assign(document.createElement("div"), { className: "badge", textContent: "? for help" }));
  return editor;
}

installTestHook(start());
