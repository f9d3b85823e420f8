// The shot view: the camera placed exactly where a photo was taken (the server's pinhole camera,
// principal point included, as a custom projection matrix), reached by a short flight from the
// current view, and the undistorted photo over the 3D content with adjustable opacity. The photo
// is letterboxed into the viewport; an SVG in the photo's pixels carries what tools draw on it.
import * as THREE from "three";
import type { Api, Shot, ShotCamera, Vec2 } from "./api";
import type { Viewport } from "./scene";

const FLIGHT_MS = 600;
const SVG = "http://www.w3.org/2000/svg";

export class ShotView {
  /** The shot shown, or null in the free 3D view. */
  shot: Shot | null = null;
  /** The server's camera of that shot (rays through its photo: the texture brush); null in the 3D view. */
  placed: ShotCamera | null = null;
  readonly camera = new THREE.PerspectiveCamera();
  /** What tools draw on the photo, in its pixels (viewBox 0 0 width height). */
  readonly drawing: SVGSVGElement;
  private readonly photo = document.createElement("img");
  private exact = new THREE.Matrix4();        // the shot's projection for the image's own aspect
  private restoreView: (() => void) | null = null;
  private flight = 0;
  private landed: (() => void) | null = null;   // resolves the flight under way
  private listeners: (() => void)[] = [];
  private landedListeners: (() => void)[] = [];
  private layers = new Map<string, SVGGElement>();
  /** Whether the flight has ended at the shot and its photo is shown. */
  landedAt = false;
  opacity = 0.75;

  constructor(private readonly viewport: Viewport, private readonly api: Api) {
    this.photo.className = "shot-photo";
    this.photo.alt = "";
    this.drawing = document.createElementNS(SVG, "svg");
    this.drawing.setAttribute("class", "shot-drawing");
    this.drawing.setAttribute("preserveAspectRatio", "none");
    viewport.container.append(this.photo, this.drawing);
    this.showOverlay(false);
    this.camera.up.set(0, 0, 1);
    new ResizeObserver(() => this.fit()).observe(viewport.container);
  }

  /** Called when another shot is entered (the flight starts) or the shot view is left. */
  onChange(listener: () => void): void { this.listeners.push(listener); }

  /** Called once the flight has landed and the photo shows (what is drawn on it can be placed). */
  onLanded(listener: () => void): void { this.landedListeners.push(listener); }

  /** A group of the drawing for one tool, stacked by `z` (lower first), made on first use. */
  layer(name: string, z: number): SVGGElement {
    let group = this.layers.get(name);
    if (!group) {
      group = document.createElementNS(SVG, "g");
      group.setAttribute("class", `layer-${name}`);
      group.dataset.z = String(z);
      const above = [...this.layers.values()].find((other) => Number(other.dataset.z) > z);
      this.drawing.insertBefore(group, above ?? null);
      this.layers.set(name, group);
    }
    return group;
  }

  get active(): boolean { return this.shot !== null; }

  /** Fly to `shot` from wherever the camera is now and show its photo once there. */
  async enter(shot: Shot): Promise<void> {
    const { near, far } = this.depthRange();
    const placed = await this.api.shotCamera(shot.id, near, far);
    const from = this.viewport.camera as THREE.PerspectiveCamera;
    const start = { position: from.position.clone(), quaternion: from.quaternion.clone(), projection: from.projectionMatrix.clone() };
    if (!this.restoreView) this.restoreView = this.viewport.saveView();
    this.shot = shot;
    this.placed = placed;
    this.landedAt = false;
    this.showOverlay(false);
    this.exact.fromArray(placed.projection.flat()).transpose(); // row-major rows -> three's column-major
    const target = this.pose(placed);
    this.viewport.controls.enabled = false;
    this.viewport.camera = this.camera;
    this.photo.src = this.api.shotImageUrl(shot.id, this.imageSide(shot));
    this.listeners.forEach((listener) => listener());
    await this.fly(start, target);
    if (this.shot !== shot) return; // left or moved on during the flight
    this.fit();
    this.showOverlay(true);
    await this.photo.decode().catch(() => undefined); // a missing photo leaves the 3D view showing
    if (this.shot !== shot) return;
    this.landedAt = true;
    this.viewport.requestRender();
    this.landedListeners.forEach((listener) => listener());
  }

  /** Back to the free 3D view the shot view was entered from. */
  exit(): void {
    if (!this.shot) return;
    this.land();
    this.shot = null;
    this.placed = null;
    this.landedAt = false;
    this.showOverlay(false);
    this.viewport.controls.enabled = true;
    this.restoreView?.();
    this.restoreView = null;
    this.listeners.forEach((listener) => listener());
  }

  setOpacity(opacity: number): void {
    this.opacity = opacity;
    this.photo.style.opacity = String(opacity);
  }

  /** Photo pixel (undistorted, centre of the top-left pixel at 0.5) under client coordinates. */
  pixelAt(clientX: number, clientY: number): Vec2 {
    const { left, top, scale } = this.frame();
    const rect = this.viewport.container.getBoundingClientRect();
    return [(clientX - rect.left - left) / scale, (clientY - rect.top - top) / scale];
  }

  /** Client coordinates of a photo pixel. */
  clientOf([x, y]: Vec2): { x: number; y: number } {
    const { left, top, scale } = this.frame();
    const rect = this.viewport.container.getBoundingClientRect();
    return { x: rect.left + left + x * scale, y: rect.top + top + y * scale };
  }

  private pose(placed: ShotCamera): { position: THREE.Vector3; quaternion: THREE.Quaternion; projection: THREE.Matrix4 } {
    const world = new THREE.Matrix4().fromArray(placed.matrix_world.flat()).transpose();
    const position = new THREE.Vector3(), quaternion = new THREE.Quaternion();
    world.decompose(position, quaternion, new THREE.Vector3());
    return { position: position.sub(this.viewport.origin), quaternion, projection: this.letterboxed() };
  }

  private fly(start: { position: THREE.Vector3; quaternion: THREE.Quaternion; projection: THREE.Matrix4 },
    target: { position: THREE.Vector3; quaternion: THREE.Quaternion; projection: THREE.Matrix4 }): Promise<void> {
    this.land(); // a flight still under way ends where it is
    const began = performance.now();
    return new Promise((done) => {
      this.landed = done;
      const step = () => {
        const t = Math.min(1, (performance.now() - began) / FLIGHT_MS);
        const eased = t * t * (3 - 2 * t);
        this.camera.position.lerpVectors(start.position, target.position, eased);
        this.camera.quaternion.slerpQuaternions(start.quaternion, target.quaternion, eased);
        const a = start.projection.elements, b = target.projection.elements;
        this.camera.projectionMatrix.fromArray(a.map((value, i) => value + (b[i] - value) * eased));
        this.camera.projectionMatrixInverse.copy(this.camera.projectionMatrix).invert();
        this.camera.updateMatrixWorld(true);
        this.viewport.cameraMoved();
        if (t < 1) this.flight = requestAnimationFrame(step);
        else this.land();
      };
      step();
    });
  }

  private land(): void {
    cancelAnimationFrame(this.flight);
    this.landed?.();
    this.landed = null;
  }

  /** The exact projection squeezed so that the photo's frame sits letterboxed in the viewport. */
  private letterboxed(): THREE.Matrix4 {
    const { scale } = this.frame();
    const { clientWidth, clientHeight } = this.viewport.container;
    const shot = this.shot!;
    const squeeze = new THREE.Matrix4().makeScale((scale * shot.width) / clientWidth, (scale * shot.height) / clientHeight, 1);
    return squeeze.multiply(this.exact);
  }

  /** The photo's place in the viewport (CSS pixels from its top-left) and its scale. */
  private frame(): { left: number; top: number; scale: number } {
    const { clientWidth, clientHeight } = this.viewport.container;
    const shot = this.shot;
    if (!shot) return { left: 0, top: 0, scale: 1 };
    const scale = Math.min(clientWidth / shot.width, clientHeight / shot.height);
    return { left: (clientWidth - scale * shot.width) / 2, top: (clientHeight - scale * shot.height) / 2, scale };
  }

  private fit(): void {
    const shot = this.shot;
    if (!shot) return;
    const { left, top, scale } = this.frame();
    for (const element of [this.photo, this.drawing] as (HTMLElement | SVGSVGElement)[]) {
      Object.assign(element.style, { left: `${left}px`, top: `${top}px`, width: `${scale * shot.width}px`,
        height: `${scale * shot.height}px` });
    }
    this.drawing.setAttribute("viewBox", `0 0 ${shot.width} ${shot.height}`);
    if (this.landed) return; // mid-flight the flight sets the matrix
    this.camera.projectionMatrix.copy(this.letterboxed());
    this.camera.projectionMatrixInverse.copy(this.camera.projectionMatrix).invert();
    this.viewport.requestRender();
  }

  private showOverlay(on: boolean): void {
    this.photo.style.display = on ? "block" : "none";
    this.drawing.style.display = on ? "block" : "none";
    this.photo.style.opacity = String(this.opacity);
  }

  private imageSide(shot: Shot): number {
    const wanted = Math.max(this.viewport.container.clientWidth, this.viewport.container.clientHeight) * devicePixelRatio;
    const side = [512, 1024, 2048, 4096].find((s) => s >= wanted) ?? 4096; // a few sizes: the server caches each
    return Math.min(side, Math.max(shot.width, shot.height));
  }

  /** Near and far planes that hold the whole model from wherever the shots are. */
  private depthRange(): { near: number; far: number } {
    const box = new THREE.Box3().setFromObject(this.viewport.polygons.group);
    const size = box.isEmpty() ? 100 : box.getSize(new THREE.Vector3()).length();
    return { near: size / 500, far: size * 50 };
  }
}
