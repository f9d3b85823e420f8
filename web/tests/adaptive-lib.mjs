// Shared by the adaptive-sampling test and benchmark: open bench/adaptive.html in headless Chromium
// over a static server, set scenes up, compare shadow terms, and a CPU ray-cast reference.
import { readFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
import { launchChromium } from "./lib/browser.mjs";
import { serveDist } from "./lib/serve-dist.mjs";

export const HOUSE_GLB = fileURLToPath(new URL("../bench/assets/house.glb", import.meta.url));

/** Resolves to { page, setup(options), close() }; page errors fail the run. */
export async function openBench() {
  const server = await serveDist();
  const browser = await launchChromium();
  const page = await browser.newPage();
  const problems = [];
  page.on("pageerror", (error) => problems.push(`page error: ${error.message}`));
  page.on("console", (message) => { if (message.type() === "error" || message.type() === "warning") problems.push(`console: ${message.text()}`); });
  await page.goto(`${server.url}/bench/adaptive.html`);
  await page.waitForFunction(() => window.__adaptive !== undefined);
  const glb = readFileSync(HOUSE_GLB).toString("base64");
  const check = () => { if (problems.length) throw new Error(problems.splice(0).join("\n")); };
  return {
    page,
    check,
    async setup(options) {
      await page.evaluate((o) => window.__adaptive.setup(o), options.scene === "box" ? options : { ...options, glb });
      check();
    },
    async call(name, ...args) {
      const result = await page.evaluate(({ name, args }) => window.__adaptive[name](...args), { name, args });
      check();
      return result;
    },
    async close() { await browser.close(); await server.close(); },
  };
}

/** Mean and 99th percentile of |a − b| over the pixels covered in both. */
export function errors(a, b) {
  const diffs = [];
  for (let i = 0; i < a.psi.length; i++) {
    if (a.covered[i] > 0.5 && b.covered[i] > 0.5) diffs.push(Math.abs(a.psi[i] - b.psi[i]));
  }
  diffs.sort((x, y) => x - y);
  const mean = diffs.reduce((s, d) => s + d, 0) / diffs.length;
  return { mean, p99: diffs[Math.min(diffs.length - 1, Math.floor(0.99 * diffs.length))], pixels: diffs.length };
}

/** Does the segment from p to q pass through the box [lo, hi] (slab test, ends excluded)? */
function segmentHitsBox(p, q, lo, hi) {
  let t0 = 1e-4, t1 = 1 - 1e-4;
  for (let k = 0; k < 3; k++) {
    const d = q[k] - p[k];
    if (Math.abs(d) < 1e-12) {
      if (p[k] < lo[k] || p[k] > hi[k]) return false;
      continue;
    }
    let a = (lo[k] - p[k]) / d, b = (hi[k] - p[k]) / d;
    if (a > b) [a, b] = [b, a];
    t0 = Math.max(t0, a);
    t1 = Math.min(t1, b);
    if (t0 > t1) return false;
  }
  return true;
}

/** Brute force on the CPU: at each pixel's surface point (nudged off its surface along the normal),
 * the fraction of the light's points whose segment to it crosses a box. */
export function rayCastReference(gbuffer, lightPoints, boxes) {
  const n = gbuffer.position.length / 4;
  const psi = new Array(n).fill(0), covered = new Array(n).fill(0);
  for (let i = 0; i < n; i++) {
    if (gbuffer.position[4 * i + 3] <= 0) continue;   // w: view depth, 0 where no surface
    covered[i] = 1;
    const p = [0, 1, 2].map((k) => gbuffer.position[4 * i + k] + 1e-3 * gbuffer.normal[4 * i + k]);
    let blocked = 0;
    for (const s of lightPoints) if (boxes.some(([lo, hi]) => segmentHitsBox(p, s, lo, hi))) blocked++;
    psi[i] = blocked / lightPoints.length;
  }
  return { psi, covered };
}
