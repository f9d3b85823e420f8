// The point cloud as THREE.Points with level of detail: loaded progressively up to a point budget
// (a user setting), drawn in full when the view is still and only a random prefix while it moves.
// Coloured by segment, RGB or height.
import * as THREE from "three";
import type { Api, CloudInfo } from "./api";

export type CloudColoring = "segment" | "rgb" | "height";

/** The choices offered for the point budget (the most points loaded and drawn when still). */
export const POINT_BUDGETS = [250_000, 1_000_000, 2_000_000, 5_000_000];
const DEFAULT_BUDGET = 2_000_000;
const BUDGET_KEY = "snapwright.pointBudget"; // localStorage: the budget is kept across sessions
/** Points drawn per frame while the camera moves; also the first, coarse level that is loaded. */
export const MOVING_BUDGET = 250_000;
const SHUFFLE_SEED = 0x5eed_c10d;
const SELECTED_POINTS = new THREE.Color(0xff9d2e); // a selected segment, as a selected polygon

/** What is loaded and drawn, for the toolbar and the test hook. */
export interface CloudState {
  total: number;     // points in the project's cloud
  budget: number;    // the user's point budget
  loaded: number;    // points in the GPU buffers now
  drawn: number;     // points the next frame draws
  moving: boolean;   // drawing the moving budget
  loading: boolean;  // a finer level is on its way
}

export class CloudLayer {
  readonly points: THREE.Points;
  private positions: Float32Array = new Float32Array();
  private labels: Int32Array = new Int32Array();
  private rgb: Uint8Array | null = null;
  private coloring: CloudColoring = "segment";
  private highlighted: number | null = null;
  private info: CloudInfo | null = null;
  private api: Api | null = null;
  private total = 0;
  private moving = false;
  private loading = 0; // generation of the load in progress, 0 when none
  private generation = 0;
  private listeners: (() => void)[] = [];
  budget = readBudget();

  constructor() {
    const material = new THREE.PointsMaterial({ size: 2, sizeAttenuation: false, vertexColors: true });
    this.points = new THREE.Points(new THREE.BufferGeometry(), material);
    this.points.frustumCulled = false;
  }

  get loaded(): number {
    return this.labels.length;
  }

  state(): CloudState {
    return { total: this.total, budget: this.budget, loaded: this.loaded, drawn: this.drawCount(),
      moving: this.moving, loading: this.loading !== 0 };
  }

  onChange(listener: () => void): void {
    this.listeners.push(listener);
  }

  /** Fetch the cloud level by level: resolves with the coarse level in place; `refined` resolves
   * when the budget is loaded (or a newer load took over). `shift` moves the buffers from the
   * cloud's offset into the scene's frame. */
  async load(api: Api, info: CloudInfo, shift: THREE.Vector3): Promise<{ refined: Promise<void> }> {
    this.api = api;
    this.info = info;
    this.total = info.points;
    this.points.position.copy(shift);
    const generation = ++this.generation;
    if (!info.points) {
      // no cloud (or none any more): drop what an earlier project's cloud left
      this.loading = 0;
      this.adopt(new Float32Array(), new Int32Array(), null);
      return { refined: Promise.resolve() };
    }
    const target = Math.min(this.budget, this.total);
    const coarse = Math.min(MOVING_BUDGET, target);
    this.loading = generation;
    await this.fetchLevel(coarse, generation);
    return { refined: this.refine(target, generation) };
  }

  /** Change the point budget: a smaller one drops the tail of the (shuffled) buffers at once, a
   * larger one fetches the bigger subset (the server's subsets grow by extension). */
  async setBudget(budget: number): Promise<void> {
    this.budget = budget;
    try { localStorage.setItem(BUDGET_KEY, String(budget)); } catch { /* private mode: not kept */ }
    const target = Math.min(budget, this.total);
    const generation = ++this.generation;
    if (!this.api || !this.info || target === this.loaded) {
      this.loading = 0;
      this.changed();
      return;
    }
    if (target < this.loaded) {
      // the buffers are in random order, so their first `target` points are a fair subsample
      this.loading = 0;
      this.adopt(this.positions.slice(0, 3 * target), this.labels.slice(0, target),
        this.rgb ? this.rgb.slice(0, 3 * target) : null);
      return;
    }
    this.loading = generation;
    this.changed();
    await this.refine(target, generation);
  }

  /** While the camera moves only the first MOVING_BUDGET points are drawn. */
  setMoving(moving: boolean): void {
    if (moving === this.moving) return;
    this.moving = moving;
    this.points.geometry.setDrawRange(0, this.drawCount());
    this.changed();
  }

  drawCount(): number {
    return this.moving ? Math.min(this.loaded, MOVING_BUDGET) : this.loaded;
  }

  /** Draw the points of `segment` in the selection colour (null: none). */
  highlight(segment: number | null): void {
    if (segment === this.highlighted) return;
    this.highlighted = segment;
    this.color(this.coloring);
  }

  /** The drawn point nearest the viewer within `radius` px of the pointer at `ndc` (viewport of
   * `width` x `height` px): its segment and its position in the scene's frame; undefined over
   * empty space or unclaimed points. */
  pickPoint(camera: THREE.Camera, ndc: THREE.Vector2, width: number, height: number, radius = 5):
    { segment: number; position: THREE.Vector3 } | undefined {
    this.points.updateMatrixWorld();
    const m = new THREE.Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse)
      .multiply(this.points.matrixWorld).elements;
    const [rx, ry] = [(2 * radius) / width, (2 * radius) / height]; // the radius in NDC units
    const p = this.positions;
    let best = -1;
    let bestDepth = Infinity;
    for (let i = 0, n = this.drawCount(); i < n; i++) {
      const [x, y, z] = [p[3 * i], p[3 * i + 1], p[3 * i + 2]];
      const w = m[3] * x + m[7] * y + m[11] * z + m[15];
      if (w <= 0) continue;
      const dx = (m[0] * x + m[4] * y + m[8] * z + m[12]) / w - ndc.x;
      const dy = (m[1] * x + m[5] * y + m[9] * z + m[13]) / w - ndc.y;
      if ((dx / rx) ** 2 + (dy / ry) ** 2 > 1) continue;
      const depth = (m[2] * x + m[6] * y + m[10] * z + m[14]) / w;
      if (depth < -1 || depth > bestDepth) continue;
      bestDepth = depth;
      best = i;
    }
    if (best < 0 || this.labels[best] < 0) return undefined;
    const position = new THREE.Vector3(p[3 * best], p[3 * best + 1], p[3 * best + 2]).add(this.points.position);
    return { segment: this.labels[best], position };
  }

  /** The mean of the loaded points of `segment` in the scene's frame, if any are loaded. */
  centroidOf(segment: number): THREE.Vector3 | undefined {
    const sum = new THREE.Vector3();
    let count = 0;
    for (let i = 0; i < this.labels.length; i++) {
      if (this.labels[i] !== segment) continue;
      sum.x += this.positions[3 * i];
      sum.y += this.positions[3 * i + 1];
      sum.z += this.positions[3 * i + 2];
      count++;
    }
    return count ? sum.divideScalar(count).add(this.points.position) : undefined;
  }

  color(coloring: CloudColoring): void {
    this.coloring = coloring;
    const count = this.labels.length;
    if (count === 0) return;
    const colors = new Uint8Array(count * 3);
    if (coloring === "rgb" && this.rgb) {
      // sRGB bytes to the linear working space, through a table
      const table = new Uint8Array(256);
      const color = new THREE.Color();
      for (let v = 0; v < 256; v++) table[v] = Math.round(255 * color.setRGB(v / 255, 0, 0, THREE.SRGBColorSpace).r);
      for (let i = 0; i < colors.length; i++) colors[i] = table[this.rgb[i]];
    } else if (coloring === "height") {
      const box = this.points.geometry.boundingBox;
      const [low, high] = box ? [box.min.z, box.max.z] : [0, 1];
      const steps = 256;
      const palette = new Uint8Array(3 * steps);
      const color = new THREE.Color();
      for (let s = 0; s < steps; s++) writeColor(color.setHSL(0.66 * (1 - s / (steps - 1)), 0.8, 0.5), palette, s);
      const scale = (steps - 1) / Math.max(high - low, 1e-9);
      for (let i = 0; i < count; i++) {
        const s = Math.min(steps - 1, Math.max(0, Math.round((this.positions[3 * i + 2] - low) * scale)));
        colors[3 * i] = palette[3 * s];
        colors[3 * i + 1] = palette[3 * s + 1];
        colors[3 * i + 2] = palette[3 * s + 2];
      }
    } else {
      const cache = new Map<number, number>();
      const color = new THREE.Color();
      const one = new Uint8Array(3);
      for (let i = 0; i < count; i++) {
        const label = this.labels[i];
        let packed = cache.get(label);
        if (packed === undefined) {
          writeColor(segmentColor(label, color), one, 0);
          packed = (one[0] << 16) | (one[1] << 8) | one[2];
          cache.set(label, packed);
        }
        colors[3 * i] = packed >> 16;
        colors[3 * i + 1] = (packed >> 8) & 255;
        colors[3 * i + 2] = packed & 255;
      }
    }
    if (this.highlighted !== null) {
      const selected = new Uint8Array(3);
      writeColor(SELECTED_POINTS, selected, 0);
      for (let i = 0; i < count; i++) if (this.labels[i] === this.highlighted) colors.set(selected, 3 * i);
    }
    this.points.geometry.setAttribute("color", new THREE.BufferAttribute(colors, 3, true));
  }

  /** Fetch `count` points unless a newer load has begun; ends the load it belongs to. */
  private async refine(count: number, generation: number): Promise<void> {
    try {
      if (count > this.loaded) await this.fetchLevel(count, generation);
    } finally {
      if (this.loading === generation) {
        this.loading = 0;
        this.changed();
      }
    }
  }

  private async fetchLevel(count: number, generation: number): Promise<void> {
    const api = this.api!;
    const [points, labels, colors] = await Promise.all([
      api.cloudBuffer("points", count),
      api.cloudBuffer("labels", count),
      this.info?.colors ? api.cloudBuffer("colors", count) : Promise.resolve(null),
    ]);
    if (generation !== this.generation) return; // a newer budget took over
    const positions = new Float32Array(points);
    const ids = new Int32Array(labels);
    const rgb = colors ? new Uint8Array(colors) : null;
    shuffle(positions, ids, rgb);
    this.adopt(positions, ids, rgb);
  }

  /** Put new buffers on a fresh geometry and free the old one's GPU buffers. */
  private adopt(positions: Float32Array, labels: Int32Array, rgb: Uint8Array | null): void {
    this.positions = positions;
    this.labels = labels;
    this.rgb = rgb;
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute("position", new THREE.BufferAttribute(positions, 3));
    geometry.computeBoundingBox();
    const old = this.points.geometry;
    this.points.geometry = geometry;
    old.dispose();
    this.color(this.coloring);
    geometry.setDrawRange(0, this.drawCount());
    this.changed();
  }

  private changed(): void {
    this.listeners.forEach((listener) => listener());
  }
}

/** Fisher-Yates in place with a fixed seed (xorshift32), the three buffers in step, so that any
 * prefix of them is a uniform random subsample of the cloud. */
function shuffle(positions: Float32Array, labels: Int32Array, rgb: Uint8Array | null): void {
  let state = SHUFFLE_SEED >>> 0;
  for (let i = labels.length - 1; i > 0; i--) {
    state ^= state << 13;
    state >>>= 0;
    state ^= state >>> 17;
    state ^= state << 5;
    state >>>= 0;
    const j = Math.floor((state / 4294967296) * (i + 1));
    const label = labels[i];
    labels[i] = labels[j];
    labels[j] = label;
    for (let k = 0; k < 3; k++) {
      const a = 3 * i + k, b = 3 * j + k;
      const p = positions[a];
      positions[a] = positions[b];
      positions[b] = p;
      if (rgb) {
        const c = rgb[a];
        rgb[a] = rgb[b];
        rgb[b] = c;
      }
    }
  }
}

function readBudget(): number {
  try {
    const stored = Number(localStorage.getItem(BUDGET_KEY));
    if (POINT_BUDGETS.includes(stored)) return stored;
  } catch { /* no storage */ }
  return DEFAULT_BUDGET;
}

function writeColor(color: THREE.Color, target: Uint8Array, index: number): void {
  target[3 * index] = Math.round(255 * color.r);
  target[3 * index + 1] = Math.round(255 * color.g);
  target[3 * index + 2] = Math.round(255 * color.b);
}

/** A stable, well-spread hue per segment (golden-ratio steps); unclaimed points are grey. */
function segmentColor(segment: number, target: THREE.Color): THREE.Color {
  if (segment < 0) return target.setRGB(0.45, 0.45, 0.45);
  return target.setHSL((segment * 0.618034) % 1, 0.65, 0.55);
}
