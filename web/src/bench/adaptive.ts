// The benchmark page of adaptive light-source sampling (bench/adaptive.html), driven by
// tests/adaptive*.mjs through `window.__adaptive`: set a scene up, render a sampling, read ψ and
// the G-buffer back, time frames, show the shaded result, the difference image or the debug view.
import { DirectionalLight, HemisphereLight, Mesh, Vector3, WebGLRenderer, type Material } from "three";
import { AreaLightShadows, type AreaShadowSettings, type Sampling, type ShadowFrame } from "../render/arealight";
import { ComparisonView, drawSamplePoints } from "../render/adaptive/debug";
import { receiveAreaShadow } from "../render/adaptive/mask-material";
import { makeScene, type BenchScene, type SceneName } from "./adaptive-scenes";

interface Setup {
  scene: SceneName;
  width: number;
  height: number;
  /** The building as base64 (scenes other than "box"). */
  glb?: string;
  settings?: Partial<AreaShadowSettings>;
  /** Another side for the scene's (square) light, in metres. */
  lightSize?: number;
}

const canvas = document.getElementById("view") as HTMLCanvasElement;
const pointsCanvas = document.getElementById("points") as HTMLCanvasElement;
const renderer = new WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setClearColor(0x1d2126);

let bench: BenchScene | null = null;
let shadows: AreaLightShadows | null = null;
let debugView: ComparisonView | null = null;
let last: ShadowFrame | null = null;

function need<T>(value: T | null): T {
  if (value === null) throw new Error("call __adaptive.setup first");
  return value;
}

function decode(base64: string): ArrayBuffer {
  const bytes = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
  return bytes.buffer;
}

async function setup(options: Setup): Promise<void> {
  shadows?.dispose();
  debugView?.dispose();
  renderer.setSize(options.width, options.height, false);
  bench = await makeScene(options.scene, options.width / options.height, options.glb ? decode(options.glb) : null);
  if (options.lightSize) bench.light.width = bench.light.height = options.lightSize;
  shadows = new AreaLightShadows(renderer, bench.light, options.settings);
  shadows.bounds = bench.bounds;
  shadows.setSize(options.width, options.height);
  debugView = new ComparisonView(shadows.comparison);
  // the area light's direct light: one directional light from its centre, dimmed by ψ
  const sun = new DirectionalLight(0xffffff, 2.2);
  sun.position.copy(bench.light.position);
  bench.scene.add(sun, sun.target, new HemisphereLight(0xbcd0ff, 0x403830, 0.9));
  const mask = shadows.maskUniform;
  bench.scene.traverse((object) => { if ((object as Mesh).isMesh) receiveAreaShadow((object as Mesh).material as Material, mask); });
}

/** Shadows for the current scene, then the shaded frame on the canvas. */
function frame(sampling: Sampling): ShadowFrame {
  const b = need(bench), s = need(shadows);
  last = s.render(b.scene, b.camera, sampling);
  renderer.setRenderTarget(null);
  renderer.render(b.scene, b.camera);
  return last;
}

/** Median wall time of `rounds` frames per sampling, taken in turns (so a change in the machine's
 * load hits all alike) after one untimed frame each; every frame ends with a one-pixel read. */
function time(samplings: Sampling[], rounds: number): { median_ms: number; frames_ms: number[]; frame: ShadowFrame }[] {
  const s = need(shadows);
  const runs = samplings.map((sampling) => {
    const frame_ = frame(sampling);
    s.sync();
    return { frames_ms: [] as number[], frame: frame_ };
  });
  for (let round = 0; round < rounds; round++) {
    samplings.forEach((sampling, k) => {
      const start = performance.now();
      runs[k].frame = frame(sampling);
      s.sync();
      runs[k].frames_ms.push(performance.now() - start);
    });
  }
  return runs.map((run) => {
    const sorted = [...run.frames_ms].sort((a, b) => a - b);
    return { ...run, median_ms: sorted[Math.floor(sorted.length / 2)] };
  });
}

/** ψ and coverage, row-major from the bottom row. */
function mask(): { width: number; height: number; psi: number[]; covered: number[] } {
  const s = need(shadows);
  const data = s.readMask();
  const n = data.length / 4;
  return {
    width: s.gbuffer.width, height: s.gbuffer.height,
    psi: Array.from({ length: n }, (_, i) => data[4 * i]),
    covered: Array.from({ length: n }, (_, i) => data[4 * i + 3]),
  };
}

/** World positions and normals of the camera's pixels (for a CPU reference), bottom row first. */
function gbuffer(): { position: number[]; normal: number[] } {
  const s = need(shadows);
  const read = (index: number) => {
    const out = new Float32Array(4 * s.gbuffer.width * s.gbuffer.height);
    renderer.readRenderTargetPixels(s.gbuffer.target, 0, 0, s.gbuffer.width, s.gbuffer.height, out, undefined, index);
    return Array.from(out);
  };
  return { position: read(0), normal: read(1) };
}

/** The world positions of the uniform lattice's sampling points (the ground truth's). */
function latticePoints(): number[][] {
  const b = need(bench), s = need(shadows);
  const n = 2 ** s.settings.uniformDepth;
  const points: number[][] = [];
  for (let j = 0; j <= n; j++) for (let i = 0; i <= n; i++) points.push(b.light.worldPoint(i / n, j / n, new Vector3()).toArray());
  return points;
}

function boxes(): number[][][] {
  return need(bench).boxes.map((box) => [box.min.toArray(), box.max.toArray()]);
}

/** The debug view: the root quad's comparison target colour-coded, the sampling points beside it. */
function debug(): void {
  need(shadows).drawComparison(need(debugView));
  drawSamplePoints(pointsCanvas, need(last).points);
}

/** A PNG (data URL) of a heat map of |a − b| × scale over the view, rows given bottom-up. */
function differenceImage(a: number[], b: number[], width: number, height: number, scale: number): string {
  const image = document.createElement("canvas");
  Object.assign(image, { width, height });
  const context = image.getContext("2d")!;
  const pixels = context.createImageData(width, height);
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      const d = Math.min(1, Math.abs(a[(height - 1 - y) * width + x] - b[(height - 1 - y) * width + x]) * scale);
      pixels.data.set([255 * Math.min(1, 2 * d), 255 * Math.max(0, 2 * d - 1), 40, 255], 4 * (y * width + x));
    }
  }
  context.putImageData(pixels, 0, 0);
  return image.toDataURL("image/png");
}

function screenshot(): string {
  return canvas.toDataURL("image/png");
}

const api = { setup, frame, time, mask, gbuffer, latticePoints, boxes, debug, differenceImage, screenshot };
declare global {
  interface Window { __adaptive: typeof api }
}
window.__adaptive = api;
