// The benchmark and test bed (bench/temporal.html): builds a scene and a set of shadow renderers, renders
// them frame by frame in one WebGL2 context, times each frame to a 1-pixel readPixels (gl.finish does not
// block in Chromium), and reads shadow values back to compare them. Driven from Node through
// window.temporal (web/tests/temporal.mjs, web/tests/temporal-bench.mjs).
import { FloatType, NearestFilter, RGBAFormat, WebGLRenderTarget, WebGLRenderer } from "three";
import { Compositor } from "./composite";
import { FullscreenPass, screenMaterial } from "../common/fullscreen";
import { PcssRenderer, ShadowRenderer } from "./pcssframe";
import { FrameScene, SceneName, buildScene } from "./scenes";
import { ErrorControl, TemporalPcss, TemporalPcssOptions } from "./temporalpcss";

export interface StrategySpec {
  name: string;
  /** omitted: the PCSS baseline */
  errorControl?: ErrorControl;
  movementOrder?: TemporalPcssOptions["movementOrder"];
  ablation?: TemporalPcssOptions["ablation"];
}

export interface Setup {
  scene: SceneName;
  width: number;
  height: number;
  mapSize: number;
  strategies: StrategySpec[];
}

export interface Comparison {
  /** mean |value - reference| over the pixels that show a surface */
  meanDiff: number;
  maxDiff: number;
  /** share of surface pixels recomputed by PCSS / refreshed this frame */
  recomputed: number;
  refreshed: number;
  /** pixels the reference got lighter at since the last comparison (a shadow left them), and the largest
   *  difference there */
  leftPixels: number;
  leftMaxDiff: number;
}

const READBACK = /* glsl */ `
precision highp float;
uniform sampler2D shadowMap;
uniform sampler2D statusMap;
uniform bool hasStatus;
layout(location = 0) out vec4 values;
void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  vec2 shadow = texelFetch(shadowMap, pixel, 0).rg;
  values = vec4(shadow, hasStatus ? texelFetch(statusMap, pixel, 0).a : 1.0, 1.0);
}`;

const canvas = document.getElementById("view") as HTMLCanvasElement;
const renderer = new WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
const gl = renderer.getContext() as WebGL2RenderingContext;
const compositor = new Compositor();
const fullscreen = new FullscreenPass();
const readback = screenMaterial(READBACK, { shadowMap: { value: null }, statusMap: { value: null }, hasStatus: { value: false } });
const pixel = new Uint8Array(4);

let state: {
  setup: Setup; world: FrameScene; renderers: Map<string, ShadowRenderer>; target: WebGLRenderTarget;
  previousReference: Float32Array | null; frames: number;
} | null = null;

function setup(spec: Setup): void {
  state?.renderers.forEach((r) => r.dispose());
  state?.target.dispose();
  renderer.setPixelRatio(1);
  renderer.setSize(spec.width, spec.height, false);
  const world = buildScene(spec.scene, spec.width / spec.height);
  const options = { ...world.light, mapSize: spec.mapSize };
  const renderers = new Map<string, ShadowRenderer>(spec.strategies.map((s) => [s.name, s.errorControl === undefined
    ? new PcssRenderer(spec.width, spec.height, options)
    : new TemporalPcss(spec.width, spec.height, { ...options, ...s })]));
  const target = new WebGLRenderTarget(spec.width, spec.height, {
    type: FloatType, format: RGBAFormat, minFilter: NearestFilter, magFilter: NearestFilter, depthBuffer: false,
  });
  state = { setup: spec, world, renderers, target, previousReference: null, frames: 0 };
}

function current() {
  if (state === null) throw new Error("temporal: setup() first");
  return state;
}

/** Render `frame` with every renderer (in an order that rotates per frame); milliseconds each. */
function frame(index: number, debug = false): Record<string, number> {
  const { world, renderers } = current();
  const entries = [...renderers.entries()];
  const times: Record<string, number> = {};
  const n = entries.length;
  entries.forEach((_, k) => {
    const [name, shadows] = entries[(((k + index) % n) + n) % n];
    world.update(index, shadows.pcss.camera);
    renderer.setRenderTarget(null);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);   // nothing left over from before
    const start = performance.now();
    shadows.render(renderer, world.scene, world.camera);
    if (debug) compositor.render(renderer, shadows);
    else shadows.present(renderer);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
    times[name] = performance.now() - start;
  });
  current().frames++;
  return times;
}

function read(shadows: ShadowRenderer): Float32Array {
  const { target, setup: { width, height } } = current();
  const u = readback.uniforms;
  u.shadowMap.value = shadows.shadow;
  u.statusMap.value = shadows.status ?? shadows.shadow;
  u.hasStatus.value = shadows.status !== null;
  fullscreen.render(renderer, readback, target);
  const values = new Float32Array(width * height * 4);
  renderer.readRenderTargetPixels(target, 0, 0, width, height, values);
  return values;
}

/** Compare every renderer's latest frame with `reference`'s. */
function compare(reference: string): Record<string, Comparison> {
  const s = current();
  const ref = read(s.renderers.get(reference)!);
  const left = s.previousReference;
  const result: Record<string, Comparison> = {};
  s.renderers.forEach((shadows, name) => {
    const values = name === reference ? ref : read(shadows);
    let surface = 0, sum = 0, max = 0, recomputed = 0, refreshed = 0, leftPixels = 0, leftMax = 0;
    for (let i = 0; i < ref.length; i += 4) {
      if (ref[i + 1] <= 0) continue;
      const diff = Math.abs(values[i] - ref[i]);
      surface++;
      sum += diff;
      max = Math.max(max, diff);
      if (values[i + 2] > 0.75) recomputed++;
      else if (values[i + 2] > 0.25) refreshed++;
      if (left !== null && ref[i] - left[i] > 0.01) {
        leftPixels++;
        leftMax = Math.max(leftMax, diff);
      }
    }
    const n = Math.max(surface, 1);
    result[name] = { meanDiff: sum / n, maxDiff: max, recomputed: recomputed / n, refreshed: refreshed / n,
      leftPixels, leftMaxDiff: leftMax };
  });
  s.previousReference = ref;
  return result;
}

/** One renderer's latest shadow values, row by row from the bottom (for difference pictures). */
function values(name: string): number[] {
  const all = read(current().renderers.get(name)!);
  return Array.from({ length: all.length / 4 }, (_, i) => all[4 * i]);
}

/** Draw one renderer's latest frame to the canvas (debug: Fig. 4.1's recomputed pixels in red). */
function show(name: string, debug = false): void {
  const shadows = current().renderers.get(name)!;
  if (debug) compositor.render(renderer, shadows);
  else shadows.present(renderer);
}

const api = { setup, frame, compare, values, show, ready: true };
(window as unknown as { temporal: typeof api }).temporal = api;
