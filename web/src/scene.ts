// The three.js viewport: z-up scene, perspective and orthographic cameras, orbit controls,
// rendering on demand, picking and world-to-screen projection.
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import type { Api, CloudInfo, Model, Vec3 } from "./api";
import { CloudLayer } from "./cloud";
import { PolygonLayer } from "./polygons";

const BACKGROUND = 0x2b3036;
/** After the frame that shows the camera's last change, this long before the whole cloud is drawn again. */
const SETTLE_MS = 150;

export class Viewport {
  readonly renderer: THREE.WebGLRenderer;
  readonly scene = new THREE.Scene();
  readonly perspective = new THREE.PerspectiveCamera(45, 1, 0.05, 5000);
  readonly orthographic = new THREE.OrthographicCamera(-1, 1, 1, -1, 0.01, 5000);
  camera: THREE.Camera = this.perspective;
  readonly controls: OrbitControls;
  /** The scene's frame: world coordinates minus this, so float32 keeps millimetres. */
  readonly origin = new THREE.Vector3();
  readonly polygons = new PolygonLayer(this.origin);
  readonly cloud = new CloudLayer();
  /** Overlays (plane-view handles, sketch previews) drawn on top of the model. */
  readonly overlay = new THREE.Group();
  /** Called before each frame is drawn, told whether the camera is moving (the sun study's shadows). */
  beforeRender: ((moving: boolean) => void) | null = null;
  private renderQueued = false;
  private renderWaiters: (() => void)[] = [];
  private framed = false;
  private settleTimer = 0;

  constructor(readonly container: HTMLElement) {
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.renderer.setClearColor(BACKGROUND);
    container.appendChild(this.renderer.domElement);
    this.perspective.up.set(0, 0, 1);
    this.orthographic.up.set(0, 0, 1);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x445566, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(0.4, -0.6, 1);
    this.scene.add(sun, this.polygons.group, this.cloud.points, this.overlay);
    this.controls = new OrbitControls(this.perspective, this.renderer.domElement);
    this.controls.addEventListener("change", () => this.cameraMoved());
    this.cloud.onChange(() => this.requestRender());
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  /** Rebuild the polygons; the first model also places the scene origin and the camera. */
  setModel(model: Model): void {
    if (!this.framed && model.polygons.length) {
      if (this.origin.lengthSq() === 0) this.origin.copy(floorOfMinimum(model));
      this.polygons.setModel(model);
      this.frameAll();
      this.framed = true;
    } else {
      this.polygons.setModel(model);
    }
    this.requestRender();
  }

  /** Forget the scene frame and the camera placement, before another project's model and cloud
   * come in: the next cloud offset (or model) places the origin again and the camera reframes. */
  reset(): void {
    this.origin.set(0, 0, 0);
    this.framed = false;
  }

  /** Fetch the cloud and place it in the scene's frame (its buffers are relative to its offset).
   * Resolves once its coarse level is drawn; the finer level follows in the background. */
  async loadCloud(api: Api, info: CloudInfo): Promise<void> {
    const shift = new THREE.Vector3(...(info.offset ?? [0, 0, 0])).sub(this.origin);
    const { refined } = await this.cloud.load(api, info, shift);
    refined.catch((error) => console.warn(`the cloud's finer level did not load: ${String(error)}`));
    this.requestRender();
  }

  /** The camera changed: draw the cloud's moving budget until it has been still a moment. */
  cameraMoved(): void {
    this.cloud.setMoving(true);
    window.clearTimeout(this.settleTimer); // armed again once this change is drawn (however slow)
    this.requestRender();
  }

  /** Use `camera` (perspective for 3D, orthographic for plane view), orbiting around `target`. */
  useCamera(camera: THREE.PerspectiveCamera | THREE.OrthographicCamera, target: THREE.Vector3): void {
    this.camera = camera;
    this.controls.object = camera;
    this.controls.target.copy(target);
    this.controls.update();
    this.resize();
  }

  /** Remember the 3D view; the function returned puts it back (camera, target, orbiting). */
  saveView(): () => void {
    const position = this.perspective.position.clone();
    const target = this.controls.target.clone();
    return () => {
      this.controls.enableRotate = true;
      this.controls.touches.ONE = THREE.TOUCH.ROTATE;
      this.perspective.position.copy(position);
      this.useCamera(this.perspective, target);
    };
  }

  /** Look at `center` orthographically from the side `toward` points to, `up` upwards, showing
   * `halfHeight` above and below; with `cut`, only what lies behind `cut` in front of the centre
   * is drawn. Pan and zoom stay, orbiting stops (the view is exact). */
  viewAlong(center: THREE.Vector3, toward: THREE.Vector3, up: THREE.Vector3, halfHeight: number, cut?: number): void {
    const depth = new THREE.Box3().setFromObject(this.polygons.group).getSize(new THREE.Vector3()).length() + 10;
    const camera = this.orthographic;
    camera.position.copy(center).addScaledVector(toward.clone().normalize(), depth);
    camera.up.copy(up);
    camera.near = cut === undefined ? 0.01 : depth - cut;
    camera.far = depth * 3;
    camera.zoom = 1;
    camera.top = halfHeight;
    camera.bottom = -halfHeight;
    this.controls.enableRotate = false;
    this.controls.touches.ONE = THREE.TOUCH.PAN;
    this.useCamera(camera, center);
  }

  frameAll(): void {
    const box = new THREE.Box3().setFromObject(this.polygons.group);
    if (box.isEmpty()) return;
    const center = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3()).length();
    // a three-quarter view from the front-left, above the eaves
    this.perspective.position.copy(center).add(new THREE.Vector3(-0.45, -1.1, 0.7).normalize().multiplyScalar(size * 1.3));
    this.perspective.near = size / 500;
    this.perspective.far = size * 50;
    this.perspective.updateProjectionMatrix();
    this.useCamera(this.perspective, center);
  }

  requestRender(): void {
    if (this.renderQueued) return;
    this.renderQueued = true;
    requestAnimationFrame(() => {
      this.renderQueued = false;
      this.beforeRender?.(this.cloud.state().moving);
      this.renderer.render(this.scene, this.camera);
      if (this.cloud.state().moving) {
        window.clearTimeout(this.settleTimer);
        this.settleTimer = window.setTimeout(() => this.cloud.setMoving(false), SETTLE_MS);
      }
      this.renderWaiters.splice(0).forEach((resolve) => resolve());
    });
  }

  /** Resolves after the next frame is drawn. */
  rendered(): Promise<void> {
    return new Promise((resolve) => {
      this.renderWaiters.push(resolve);
      this.requestRender();
    });
  }

  /** A ray through the pointer, in scene coordinates. */
  rayAt(clientX: number, clientY: number): THREE.Raycaster {
    const raycaster = new THREE.Raycaster();
    raycaster.setFromCamera(this.ndcAt(clientX, clientY), this.camera);
    return raycaster;
  }

  /** The cloud segment under the pointer (its nearest drawn point within a few pixels), when no
   * polygon is there or the point lies in front of the nearest polygon by more than `margin` of
   * that polygon's distance (points scatter around their own polygon: those do not count). */
  pickSegment(clientX: number, clientY: number, margin = 0.02): number | undefined {
    const rect = this.renderer.domElement.getBoundingClientRect();
    const point = this.cloud.pickPoint(this.camera, this.ndcAt(clientX, clientY), rect.width, rect.height);
    if (!point) return undefined;
    const raycaster = this.rayAt(clientX, clientY);
    const distance = point.position.clone().sub(raycaster.ray.origin).dot(raycaster.ray.direction);
    const front = raycaster.intersectObjects(this.polygons.meshes, false)[0];
    return front && distance > front.distance * (1 - margin) ? undefined : point.segment;
  }

  private ndcAt(clientX: number, clientY: number): THREE.Vector2 {
    const rect = this.renderer.domElement.getBoundingClientRect();
    return new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
  }

  /** Polygon ids under the pointer, nearest first. */
  pick(clientX: number, clientY: number): number[] {
    const hits = this.rayAt(clientX, clientY).intersectObjects(this.polygons.meshes, false);
    const ids: number[] = [];
    for (const hit of hits) {
      const id = hit.object.userData.polygonId as number;
      if (!ids.includes(id)) ids.push(id);
    }
    return ids;
  }

  toScene(world: Vec3): THREE.Vector3 {
    return new THREE.Vector3(...world).sub(this.origin);
  }

  /** Client (CSS pixel) coordinates of a world point. */
  screenOf(world: Vec3): { x: number; y: number } {
    const ndc = this.toScene(world).project(this.camera);
    const rect = this.renderer.domElement.getBoundingClientRect();
    return { x: rect.left + ((ndc.x + 1) / 2) * rect.width, y: rect.top + ((1 - ndc.y) / 2) * rect.height };
  }

  private resize(): void {
    const { clientWidth: width, clientHeight: height } = this.container;
    if (!width || !height) return;
    this.renderer.setSize(width, height, false);
    const aspect = width / height;
    this.perspective.aspect = aspect;
    this.perspective.updateProjectionMatrix();
    // the orthographic camera keeps its height; its width follows the viewport
    const halfHeight = (this.orthographic.top - this.orthographic.bottom) / 2;
    this.orthographic.left = -halfHeight * aspect;
    this.orthographic.right = halfHeight * aspect;
    this.orthographic.updateProjectionMatrix();
    this.requestRender();
  }
}

function floorOfMinimum(model: Model): THREE.Vector3 {
  const low = [Infinity, Infinity, Infinity];
  for (const polygon of model.polygons) {
    for (const point of polygon.vertices3d) point.forEach((value, axis) => (low[axis] = Math.min(low[axis], value)));
  }
  return new THREE.Vector3(...low.map(Math.floor));
}
