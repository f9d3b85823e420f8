// window.__snapwright: what end-to-end tests need to wait for renders and read state.
import type * as THREE from "three";
import type { Model, Polygon, Vec2, Vec3 } from "./api";
import type { CloudState } from "./cloud";
import type { JobView } from "./jobs";
import type { PhotoSketchState } from "./photosketch";
import { SEGMENT_MARGIN } from "./selection";
import type { Editor } from "./ui";

export interface TestHook {
  /** Resolves once the first model is drawn. */
  ready: Promise<void>;
  model(): Model | null;
  selected(): Polygon | null;
  /** Resolves when no request is in flight and the latest state is drawn. */
  idle(): Promise<void>;
  /** Client (CSS pixel) coordinates of a world point with the current camera. */
  screenOf(point: Vec3): { x: number; y: number };
  planeView(): number | null;
  /** The camera, in scene coordinates: its position, what it orbits and its zoom. */
  camera(): { position: number[]; target: number[]; zoom: number };
  tool(): string;
  /** The point cloud: total, budget, loaded and drawn counts, moving, loading. */
  cloud(): CloudState;
  cloudVisible(): boolean;          // whether the cloud's points are drawn
  /** Turn the camera `radians` about the vertical through its target, as an orbit drag does. */
  orbit(radians: number): void;
  /** The centre of a segment's loaded points, in world coordinates (undefined: none loaded). */
  segmentCenter(segment: number): Vec3 | undefined;
  /** The polygons under these client coordinates, nearest first. */
  polygonsAt(x: number, y: number): number[];
  /** The segment a click at these client coordinates would select (undefined: none). */
  segmentAt(x: number, y: number): number | undefined;
  /** The "Open cloud…" dialog's latest job: id, state ("opened" once its project is shown), fraction. */
  job(): JobView | null;
  /** The shot the view is at (null: the free 3D view). */
  shot(): number | null;
  /** Client coordinates of a pixel of the shown photo. */
  clientOfPixel(pixel: Vec2): { x: number; y: number };
  /** The sketch on the photo: corners, snapped polygon, guidance, plane candidates. */
  photoSketch(): PhotoSketchState;
}

declare global {
  interface Window { __snapwright?: TestHook }
}

export function installTestHook(started: Promise<Editor>): void {
  let editor: Editor | null = null;
  const need = () => {
    if (!editor) throw new Error("the editor has not started yet: await __snapwright.ready");
    return editor;
  };
  window.__snapwright = {
    ready: started.then((e) => void (editor = e)),
    model: () => editor?.store.model ?? null,
    selected: () => editor?.store.selectedPolygon() ?? null,
    idle: async () => {
      const { store, viewport } = need();
      await store.quiet();
      await viewport.rendered();
    },
    screenOf: (point) => need().viewport.screenOf(point),
    planeView: () => editor?.planeView.plane?.id ?? null,
    camera: () => {
      const { viewport } = need();
      const camera = viewport.camera as THREE.PerspectiveCamera | THREE.OrthographicCamera;
      return { position: camera.position.toArray(), target: viewport.controls.target.toArray(), zoom: camera.zoom };
    },
    tool: () => editor?.tools.tool ?? "",
    job: () => editor?.openCloud.state() ?? null,
    shot: () => editor?.shotView.shot?.id ?? null,
    clientOfPixel: (pixel) => need().shotView.clientOf(pixel),
    photoSketch: () => need().photoSketch.state,
    cloud: () => need().viewport.cloud.state(),
    cloudVisible: () => need().viewport.cloud.points.visible,
    segmentCenter: (segment) => {
      const { viewport } = need();
      return viewport.cloud.centroidOf(segment)?.add(viewport.origin).toArray();
    },
    polygonsAt: (x, y) => need().viewport.pick(x, y),
    segmentAt: (x, y) => need().viewport.pickSegment(x, y, SEGMENT_MARGIN),
    orbit: (radians) => {
      const { viewport } = need();
      const offset = viewport.camera.position.clone().sub(viewport.controls.target);
      offset.applyAxisAngle(viewport.camera.up, radians);
      viewport.camera.position.copy(viewport.controls.target).add(offset);
      viewport.controls.update(); // dispatches "change", like a drag
    },
  };
  started.catch((error) => {
    const status = document.getElementById("message");
    if (status) {
      status.textContent = `the editor could not start: ${String(error)}`;
      status.className = "message error";
    }
  });
}
