// Benchmark of adaptive light-source sampling against 289 fixed samples, headless (software WebGL2).
// Usage: npm run bench:adaptive -- [--json OUT.json] [--pictures DIR] [--size WxH] [--frames N]
// Per scene (small, medium, large penumbrae, the reconstructed building): maps chosen, median (and least) frame
// time of the whole shadow frame (G-buffer, maps, comparisons, evaluation, shading; ended by a
// one-pixel read) for adaptive and for fixed sampling, and ψ's error against the fixed result, for
// adaptive and for PCSS 64/64 (the single-sample comparison).
// Pictures per scene under --pictures: the adaptive result, |adaptive − fixed| × 10, the debug view.
import { mkdirSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { errors, openBench } from "./adaptive-lib.mjs";

const args = process.argv.slice(2);
const option = (name, fallback) => { const i = args.indexOf(`--${name}`); return i >= 0 ? args[i + 1] : fallback; };
const json = option("json", null);
const pictures = option("pictures", new URL("../../docs/shadows", import.meta.url).pathname);
const [width, height] = option("size", "480x360").split("x").map(Number);
const frames = Number(option("frames", "5"));
const SCENES = ["small", "medium", "large"];

const bench = await openBench();
const save = (name, dataUrl) => writeFileSync(join(pictures, name), Buffer.from(dataUrl.split(",")[1], "base64"));
const results = {};
try {
  mkdirSync(pictures, { recursive: true });
  for (const scene of SCENES) {
    await bench.setup({ scene, width, height });
    await bench.call("frame", "uniform");
    const truth = await bench.call("mask");
    const [fixed, adaptive] = await bench.call("time", ["uniform", "adaptive"], frames);
    const mask = await bench.call("mask");
    save(`adaptive-${scene}-result.png`, await bench.call("screenshot"));
    const error = errors(mask, truth);
    save(`adaptive-${scene}-difference.png`, await bench.call("differenceImage", mask.psi, truth.psi, width, height, 10));
    await bench.call("debug");
    await bench.page.screenshot({ path: join(pictures, `adaptive-${scene}-debug.png`), clip: { x: 0, y: 0, width, height } });
    await bench.call("frame", "pcss");
    const pcss = errors(await bench.call("mask"), truth);
    results[scene] = {
      maps: adaptive.frame.maps, depth: adaptive.frame.depth, quads_tested: adaptive.frame.tested,
      frame_ms: adaptive.median_ms, frame_ms_fixed: fixed.median_ms, speedup: fixed.median_ms / adaptive.median_ms,
      // the least disturbed frame of each: steadier than the median when other work shares the CPU
      frame_ms_min: Math.min(...adaptive.frames_ms), frame_ms_fixed_min: Math.min(...fixed.frames_ms),
      speedup_min: Math.min(...fixed.frames_ms) / Math.min(...adaptive.frames_ms),
      mean_err: error.mean, p99_err: error.p99, pcss_mean_err: pcss.mean, pcss_p99_err: pcss.p99,
    };
    console.log(scene, JSON.stringify(results[scene]));
  }
  const report = { view: [width, height], map_size: 512, frames, scenes: results };
  if (json) writeFileSync(json, JSON.stringify(report, null, 2) + "\n");
} finally {
  await bench.close();
}
