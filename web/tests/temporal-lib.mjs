// Opens the temporal-PCSS test bed (bench/temporal.html from web/dist or $WEB_DIST) in headless Chromium
// and runs scenes through its window.temporal API; shared by the acceptance tests and the benchmark.
import { existsSync } from "node:fs";
import { join } from "node:path";
import { fileURLToPath } from "node:url";
import { launchChromium } from "./lib/browser.mjs";
import { serveDist } from "./lib/serve-dist.mjs";

export const DIST = process.env.WEB_DIST ?? fileURLToPath(new URL("../dist", import.meta.url));

/** Resolves to { page, close }; fails with the command that builds the page when it is missing. */
export async function openBench() {
  if (!existsSync(join(DIST, "bench", "temporal.html"))) {
    throw new Error(`${DIST}/bench/temporal.html is missing: cd web && npm run build`);
  }
  const server = await serveDist(DIST);
  const browser = await launchChromium();
  const page = await browser.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  page.on("console", (m) => { if (m.type() === "error" && !m.text().includes("404")) errors.push(m.text()); });
  await page.goto(`${server.url}/bench/temporal.html`);
  await page.waitForFunction(() => window.temporal?.ready, null, { timeout: 30000 });
  return {
    page, errors, version: browser.version(),
    close: async () => { await browser.close(); await server.close(); },
  };
}

/**
 * Run `frames` frames of a scene (after `warmup` unmeasured ones) with every strategy; per frame the
 * milliseconds of each and, with compare, each one's Comparison against the strategy named "pcss".
 */
export async function runScene(page, setup, { frames, warmup = 0, compare = true, onFrame } = {}) {
  await page.evaluate((s) => window.temporal.setup(s), setup);
  const log = [];
  for (let f = -warmup; f < frames; f++) {
    const times = await page.evaluate((i) => window.temporal.frame(i), f);
    const diffs = compare ? await page.evaluate(() => window.temporal.compare("pcss")) : null;
    if (f >= 0) log.push({ frame: f, times, diffs });
    if (onFrame && f >= 0) await onFrame(f);
  }
  return log;
}
