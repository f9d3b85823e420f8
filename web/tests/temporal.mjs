// Acceptance tests of fast PCSS by temporal coherence (issue 8), in headless Chromium, against the PCSS
// baseline rendered in the same frames (values read back with readPixels):
//   static city along the camera path: mean |temporal - PCSS| <= 0.01 in every frame after warm-up;
//   a fast box: the pixels its shadow left are within 0.01 of PCSS at once (no trail);
//   Fig. 4.6 (inner penumbra of a static awning on a moving platform) and Fig. 4.7 (outer penumbra of a
//   high drone): the paper's movement map matches PCSS, and the variants the paper fixes do not;
//   a moving light: every pixel is recomputed, so the result equals PCSS.
// Usage: node tests/temporal.mjs   (needs a build: web/dist or $WEB_DIST); exits 1 on a failed check.
import { openBench, runScene } from "./temporal-lib.mjs";

const TILED = { name: "tiled", errorControl: "tiled-refresh" };
const CATMULL_ROM = { name: "catmull-rom", errorControl: "catmull-rom" };
const PCSS = { name: "pcss" };
const failures = [];

function check(label, ok, detail) {
  console.log(`${ok ? "ok  " : "FAIL"} ${label}: ${detail}`);
  if (!ok) failures.push(label);
}

const worst = (log, name, key, from = 0) => Math.max(...log.slice(from).map((f) => f.diffs[name][key]));
const fmt = (x) => x.toFixed(4);

const { page, close, errors } = await openBench();
try {
  const small = { width: 200, height: 150, mapSize: 512 };

  const city = await runScene(page, { scene: "static", width: 240, height: 136, mapSize: 512,
    strategies: [PCSS, TILED, CATMULL_ROM] }, { frames: 60, warmup: 10 });
  for (const s of [TILED, CATMULL_ROM]) {
    const mean = worst(city, s.name, "meanDiff");
    check(`static city, ${s.name}`, mean <= 0.01, `worst per-frame mean |diff| ${fmt(mean)} over 60 frames (<= 0.01)`);
  }

  const unmarked = { ...TILED, name: "unmarked", ablation: { unmarked: true } };
  const trail = await runScene(page, { scene: "trail", ...small, strategies: [PCSS, TILED, CATMULL_ROM, unmarked] },
    { frames: 10 });
  const left = trail.slice(1).reduce((n, f) => n + f.diffs.pcss.leftPixels, 0);
  for (const s of [TILED, CATMULL_ROM]) {
    const max = worst(trail, s.name, "leftMaxDiff", 1);
    check(`no trail, ${s.name}`, left > 100 && max <= 0.01, `${left} pixels left by the shadow, largest |diff| there ${fmt(max)} (<= 0.01)`);
  }
  const trailMax = worst(trail, "unmarked", "leftMaxDiff", 1);
  check("a trail without the moving marks", trailMax > 0.1, `largest |diff| where the shadow left ${fmt(trailMax)} (> 0.1: the test sees trails)`);

  const cases = [
    ["inner-penumbra", "Fig. 4.6, inner penumbra", { name: "static-first", errorControl: "tiled-refresh", movementOrder: "static-first" }],
    ["outer-penumbra", "Fig. 4.7, outer penumbra", { name: "hard-shadow", errorControl: "tiled-refresh", ablation: { hardShadowLookup: true } }],
  ];
  for (const [scene, label, broken] of cases) {
    const log = await runScene(page, { scene, ...small, strategies: [PCSS, TILED, CATMULL_ROM, broken] }, { frames: 12 });
    for (const s of [TILED, CATMULL_ROM]) {
      const max = worst(log, s.name, "maxDiff");
      check(`${label}, ${s.name}`, max <= 0.01, `largest |diff| over 12 frames ${fmt(max)} (<= 0.01)`);
    }
    const max = worst(log, broken.name, "maxDiff");
    check(`${label}, ${broken.name} (Fig. 4.8)`, max > 0.1, `largest |diff| ${fmt(max)} (> 0.1: the case shows the artifact)`);
  }

  const light = await runScene(page, { scene: "moving-light", width: 240, height: 136, mapSize: 512,
    strategies: [PCSS, TILED, CATMULL_ROM] }, { frames: 6 });
  for (const s of [TILED, CATMULL_ROM]) {
    const max = worst(light, s.name, "maxDiff", 1);
    const share = Math.min(...light.slice(1).map((f) => f.diffs[s.name].recomputed));
    check(`moving light, ${s.name}`, max <= 1e-5 && share === 1, `largest |diff| ${max.toExponential(1)}, recomputed share ${share}`);
  }
  check("no page errors", errors.length === 0, errors.join("; ") || "none");
} finally {
  await close();
}
if (failures.length) {
  console.log(`temporal: ${failures.length} checks failed: ${failures.join(", ")}`);
  process.exit(1);
}
console.log("temporal: all checks passed");
