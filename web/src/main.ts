// Wires the editor together and exposes the test hook.
import { Api } from "./api";
import { Help } from "./help";
import { PointerRouter } from "./input";
import { mountPanels } from "./panels";
import { PlaneView } from "./planeview";
import { Viewport } from "./scene";
import { SelectionTool } from "./selection";
import { Store } from "./store";
import { installTestHook } from "./testhook";
import { Tools } from "./tools";
import { bindKeys, Editor, mountStatusBar, mountToolbar } from "./ui";

async function start(): Promise<Editor> {
  const api = new Api();
  const store = new Store(api);
  const container = document.getElementById("viewport")!;
  const viewport = new Viewport(container);
  const tools = new Tools(viewport, store);
  const planeView = new PlaneView(viewport, store, () => tools.tool === "select");
  const selection = new SelectionTool(viewport, store, () => tools.tool === "select");

  // order matters: a handle drag beats a tool click, which beats selecting
  const router = new PointerRouter(container);
  router.add(planeView);
  router.add(tools);
  router.add(selection);

  const editor: Editor = { store, viewport, planeView, tools, help: new Help(container) };
  mountToolbar(editor);
  mountStatusBar(store, planeView);
  mountPanels(store);
  bindKeys(editor);
  store.onModel(() => viewport.setModel(store.model!));

  const cloud = await api.cloud();
  // the cloud's offset becomes the scene origin, so cloud and model share one float32 frame
  if (cloud.points && cloud.offset) viewport.origin.set(...cloud.offset);
  await store.load();
  if (cloud.points) await viewport.loadCloud(api, cloud);
  await viewport.rendered();
  container.append(Object.assign(document.createElement("div"), { className: "badge", textContent: "? for help" }));
  return editor;
}

installTestHook(start());
