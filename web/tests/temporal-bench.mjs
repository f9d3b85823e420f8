// Benchmark of fast PCSS by temporal coherence (issue 8): the static, mixed and fully dynamic city and the
// moving light, each along the same scripted camera path, rendered by PCSS and by the temporal renderer
// with each error control in the same frames (interleaved, so a busy shared CPU slows all alike). Per
// scene and strategy: speed-up over PCSS (ratio of mean frame times), mean difference to PCSS, per-frame
// times and differences; a plot of frame time along the path.
// Usage: npm run bench:temporal -- [--json OUT.json] [--svg PLOT.svg] [--frames 90] [--width 640]
//        [--height 360] [--map 512]      (needs a build: web/dist or $WEB_DIST)
import { cpus } from "node:os";
import { mkdirSync, writeFileSync } from "node:fs";
import { dirname } from "node:path";
import { fileURLToPath } from "node:url";
import { openBench, runScene } from "./temporal-lib.mjs";

const args = Object.fromEntries(process.argv.slice(2).reduce((pairs, a, i, all) =>
  a.startsWith("--") ? [...pairs, [a.slice(2), all[i + 1]]] : pairs, []));
const frames = Number(args.frames ?? 90);
const settings = { width: Number(args.width ?? 640), height: Number(args.height ?? 360), mapSize: Number(args.map ?? 512),
  warmup: 10, frames, blockerSamples: 64, filterSamples: 64 };
const svgPath = args.svg ?? fileURLToPath(new URL("../../docs/shadows/temporal-frametimes.svg", import.meta.url));
const SCENES = ["static", "mixed", "dynamic", "moving-light"];
const STRATEGIES = [{ name: "pcss" }, { name: "tiled-refresh", errorControl: "tiled-refresh" },
  { name: "catmull-rom", errorControl: "catmull-rom" }];

const mean = (xs) => xs.reduce((a, b) => a + b, 0) / xs.length;
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; };
const round = (x, digits = 4) => Number(x.toFixed(digits));

const { page, close, errors, version } = await openBench();
const results = {};
try {
  for (const scene of SCENES) {
    const started = Date.now();
    const log = await runScene(page, { scene, width: settings.width, height: settings.height, mapSize: settings.mapSize,
      strategies: STRATEGIES }, { frames, warmup: settings.warmup });
    const times = Object.fromEntries(STRATEGIES.map(({ name }) => [name, log.map((f) => f.times[name])]));
    results[scene] = Object.fromEntries(STRATEGIES.map(({ name }) => {
      const diffs = log.map((f) => f.diffs[name]);
      return [name, {
        mean_ms: round(mean(times[name]), 2),
        speedup: round(mean(times.pcss) / mean(times[name]), 3),
        speedup_of_medians: round(median(times.pcss) / median(times[name]), 3),
        mean_diff: round(mean(diffs.map((d) => d.meanDiff)), 5),
        max_frame_mean_diff: round(Math.max(...diffs.map((d) => d.meanDiff)), 5),
        recomputed: round(mean(diffs.map((d) => d.recomputed)), 3),
        refreshed: round(mean(diffs.map((d) => d.refreshed)), 3),
        frame_ms: times[name].map((t) => round(t, 1)),
        frame_diff: diffs.map((d) => round(d.meanDiff, 5)),
      }];
    }));
    const line = STRATEGIES.slice(1).map(({ name }) => {
      const r = results[scene][name];
      return `${name} ${r.speedup}x (medians ${r.speedup_of_medians}x), mean diff ${r.mean_diff}, recomputed ${r.recomputed}`;
    }).join("; ");
    console.log(`${scene}: PCSS ${results[scene].pcss.mean_ms} ms/frame; ${line} (${((Date.now() - started) / 1000).toFixed(0)} s)`);
  }
} finally {
  await close();
}
if (errors.length) console.log(`page errors: ${errors.join("; ")}`);

const report = {
  command: "npm --prefix web run bench:temporal -- " + process.argv.slice(2).join(" "),
  machine: { cpu: cpus()[0]?.model ?? "unknown", cores: cpus().length, browser: `Chromium ${version}, SwiftShader WebGL2` },
  settings, scenes: results,
};
if (args.json) {
  mkdirSync(dirname(args.json), { recursive: true });
  writeFileSync(args.json, JSON.stringify(report, null, 1));
  console.log(`wrote ${args.json}`);
}
mkdirSync(dirname(svgPath), { recursive: true });
writeFileSync(svgPath, plot(results));
console.log(`wrote ${svgPath}`);

/** Frame time along the path, one panel per scene, one line per strategy. */
function plot(scenes) {
  const colours = { pcss: "#444", "tiled-refresh": "#d62728", "catmull-rom": "#1f77b4" };
  const [pw, ph, left, top, gap] = [440, 200, 50, 30, 50];
  const names = Object.keys(scenes);
  const width = left + 2 * (pw + gap), height = top + Math.ceil(names.length / 2) * (ph + gap) + 20;
  const parts = [`<svg xmlns="http://www.w3.org/2000/svg" width="${width}" height="${height}" font-family="sans-serif" font-size="11">`,
    `<rect width="100%" height="100%" fill="white"/>`,
    `<text x="${left}" y="16" font-size="13">Frame time along the camera path (${settings.width}x${settings.height}, ` +
    `${settings.mapSize}² map, 64/64 samples; Chromium + SwiftShader)</text>`];
  names.forEach((scene, k) => {
    const x0 = left + (k % 2) * (pw + gap), y0 = top + Math.floor(k / 2) * (ph + gap);
    const series = Object.entries(scenes[scene]);
    const yMax = Math.max(...series.flatMap(([, r]) => r.frame_ms)) * 1.05;
    const n = series[0][1].frame_ms.length;
    const px = (i) => x0 + (i / Math.max(n - 1, 1)) * pw, py = (t) => y0 + ph - (t / yMax) * ph;
    parts.push(`<rect x="${x0}" y="${y0}" width="${pw}" height="${ph}" fill="none" stroke="#999"/>`,
      `<text x="${x0}" y="${y0 - 6}" font-size="12">${scene}</text>`,
      `<text x="${x0 - 4}" y="${y0 + 4}" text-anchor="end">${yMax.toFixed(0)} ms</text>`,
      `<text x="${x0 - 4}" y="${y0 + ph}" text-anchor="end">0</text>`,
      `<text x="${x0 + pw}" y="${y0 + ph + 14}" text-anchor="end">frame ${n - 1}</text>`);
    series.forEach(([name, r], j) => {
      const points = r.frame_ms.map((t, i) => `${px(i).toFixed(1)},${py(t).toFixed(1)}`).join(" ");
      parts.push(`<polyline fill="none" stroke="${colours[name]}" stroke-width="1.3" points="${points}"/>`,
        `<text x="${x0 + 8}" y="${y0 + 14 + 13 * j}" fill="${colours[name]}">${name}${name === "pcss" ? "" : ` ${r.speedup}x`}</text>`);
    });
  });
  parts.push("</svg>");
  return parts.join("\n");
}
