// Adaptive light-source sampling in headless Chromium (run by tests/test_shadows_adaptive.py):
// a box on a plane against a CPU ray-cast reference, adaptive against the 289-map ground truth,
// the accumulation buffer against the texture array, the subdivision's limits, the weights.
// Prints one line per check and "adaptive: all checks passed"; exits 1 on the first failure.
import { errors, openBench, rayCastReference } from "./adaptive-lib.mjs";

const VIEW = { width: 320, height: 240 };
const HALF = { comparisonScale: 0.5 };
const results = [];
function check(name, ok, detail) {
  console.log(`${ok ? "ok" : "FAIL"} ${name}: ${JSON.stringify(detail)}`);
  if (!ok) throw new Error(`check failed: ${name}`);
  results.push(name);
}
const weightSum = (frame) => frame.points.reduce((sum, p) => sum + p.weight, 0);

const bench = await openBench();
try {
  await bench.setup({ scene: "box", ...VIEW });
  const fixed = await bench.call("frame", "uniform");
  const truth = await bench.call("mask");
  const reference = rayCastReference(await bench.call("gbuffer"), await bench.call("latticePoints"), await bench.call("boxes"));
  const shadowed = truth.psi.filter((v) => v > 0.01).length;
  check("the box casts a shadow on the plane", shadowed > 0.02 * truth.psi.length, { shadowed });
  const vsCpu = errors(truth, reference);
  check("289 uniform maps match the CPU ray cast (mean abs error <= 0.01)", fixed.maps === 289 && vsCpu.mean <= 0.01, vsCpu);
  check("uniform weights are 1/289 each", fixed.points.every((p) => Math.abs(p.weight - 1 / 289) < 1e-12), {});

  // at full resolution this box's penumbra is wide enough in pixels to need all 289 maps; the
  // comparison target at half size (the thesis's reduced setting) lets the subdivision stop early
  await bench.setup({ scene: "box", ...VIEW, settings: HALF });
  const adaptive = await bench.call("frame", "adaptive");
  const vsTruth = errors(await bench.call("mask"), truth);
  check("adaptive (half-size comparison target) matches the ground truth (mean <= 0.005, p99 <= 0.05) with fewer maps",
        vsTruth.mean <= 0.005 && vsTruth.p99 <= 0.05 && adaptive.maps < 289, { maps: adaptive.maps, ...vsTruth });
  const depths = new Set(adaptive.points.map((p) => p.depth));
  check("weights of mixed depths are normalised to 1", depths.size > 1 && Math.abs(weightSum(adaptive) - 1) < 1e-9,
        { depths: [...depths], sum: weightSum(adaptive) });

  await bench.setup({ scene: "box", ...VIEW, settings: { ...HALF, evaluation: "accumulate" } });
  const accumulated = await bench.call("frame", "adaptive");
  const vsArray = errors(await bench.call("mask"), await (async () => {
    await bench.setup({ scene: "box", ...VIEW, settings: HALF });
    await bench.call("frame", "adaptive");
    return bench.call("mask");
  })());
  check("the accumulation buffer equals the texture-array pass", accumulated.maps === adaptive.maps && vsArray.p99 < 1e-4, vsArray);

  await bench.setup({ scene: "box", ...VIEW, settings: { ...HALF, pcf: 3 } });
  await bench.call("frame", "adaptive");
  const pcf = await bench.call("mask");
  const vsPcf = errors(pcf, truth);
  check("3x3 PCF stays close to the ground truth and in [0, 1]", vsPcf.mean <= 0.01 && pcf.psi.every((v) => v >= 0 && v <= 1 + 1e-6), vsPcf);

  await bench.setup({ scene: "box", ...VIEW, settings: { maxDepth: 2 } });
  const shallow = await bench.call("frame", "adaptive");
  check("subdivision stops at the maximum depth (2: at most 25 maps)", shallow.depth === 2 && shallow.maps <= 25, { maps: shallow.maps, depth: shallow.depth });

  await bench.setup({ scene: "large", width: 160, height: 120, settings: { saturation: 2 } }); // every level tested
  const full = await bench.call("frame", "adaptive");
  check("subdivision stops at 289 maps, depth 4", full.maps === 289 && full.depth === 4 && Math.abs(weightSum(full) - 1) < 1e-9,
        { maps: full.maps, depth: full.depth, tested: full.tested });
  await bench.setup({ scene: "large", width: 160, height: 120 });
  const saturated = await bench.call("frame", "adaptive");
  check("banding over much of the view goes to 289 maps without testing every level", saturated.maps === 289 && saturated.tested < full.tested,
        { maps: saturated.maps, tested: saturated.tested });
  console.log(`adaptive: all checks passed (${results.length})`);
} catch (error) {
  console.log(String(error.stack ?? error));
  process.exitCode = 1;
} finally {
  await bench.close();
}
