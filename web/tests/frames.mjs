// Frame times of the editor's point cloud in Debian's Chromium (software WebGL), for bench/bench_editor.py.
// Usage: node frames.mjs URL BUDGET [SECONDS] [WIDTHxHEIGHT]
// Sets the point budget (the toolbar's setting, kept in localStorage), loads the editor, waits until
// the cloud is loaded up to the budget, then times frames (requestAnimationFrame to
// requestAnimationFrame) for SECONDS while the camera orbits (the moving budget is drawn) and for
// SECONDS while it is still (every loaded point is drawn). Prints one JSON object.
import { launchChromium } from "./lib/browser.mjs";

const [url, budgetArg, secondsArg = "3", sizeArg = "1280x800"] = process.argv.slice(2);
if (!url || !budgetArg) {
  console.error("usage: node frames.mjs URL BUDGET [SECONDS] [WIDTHxHEIGHT]");
  process.exit(2);
}
const budget = Number(budgetArg);
const seconds = Number(secondsArg);
const [width, height] = sizeArg.split("x").map(Number);
const LOAD_TIMEOUT = 600_000;
const MIN_FRAMES = 8; // a slow frame still gets this many samples

const browser = await launchChromium();
try {
  const page = await browser.newPage({ viewport: { width, height } });
  const problems = [];
  page.on("pageerror", (error) => problems.push(`page error: ${error.message}`));
  page.on("console", (message) => { if (message.type() === "error") problems.push(`console: ${message.text()}`); });
  await page.addInitScript((value) => localStorage.setItem("snapwright.pointBudget", String(value)), budget);

  const started = Date.now();
  await page.goto(url + "/");
  await page.waitForFunction(() => window.__snapwright !== undefined);
  await page.evaluate(() => window.__snapwright.ready);
  const firstDrawn = (Date.now() - started) / 1000; // the coarse level is on screen
  await page.waitForFunction(() => {
    const cloud = window.__snapwright.cloud();
    return !cloud.loading && cloud.loaded === Math.min(cloud.total, cloud.budget);
  }, null, { timeout: LOAD_TIMEOUT, polling: 100 });
  await page.evaluate(() => window.__snapwright.idle());
  const loaded = (Date.now() - started) / 1000;

  const timing = await page.evaluate(async ({ seconds, minFrames }) => {
    const hook = window.__snapwright;
    const sample = async (step) => {
      const times = [];
      const drawn = new Set();
      for (let i = 0; i < WARMUP; i++) { step(); await hook.idle(); } // untimed: the previous phase's frame drains
      let last = performance.now();
      const end = last + 1000 * seconds;
      while (performance.now() < end || times.length < minFrames) {
        step();
        await hook.idle();
        const now = performance.now();
        times.push(now - last);
        last = now;
        drawn.add(hook.cloud().drawn);
      }
      return { frames: times, drawn: [...drawn] };
    };
    const WARMUP = 2;
    hook.orbit(0.01);
    const moving = await sample(() => hook.orbit(0.02));
    // still: wait for the settle timer to put every point back, then redraw without moving
    while (hook.cloud().moving) await new Promise((resolve) => setTimeout(resolve, 20));
    const still = await sample(() => {});
    return { moving, still };
  }, { seconds, minFrames: MIN_FRAMES });

  const stats = (frames) => {
    const sorted = [...frames].sort((a, b) => a - b);
    const at = (q) => sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))];
    return { count: frames.length, median_ms: at(0.5), p95_ms: at(0.95), max_ms: sorted.at(-1) };
  };
  const cloud = await page.evaluate(() => window.__snapwright.cloud());
  if (problems.length) throw new Error(problems.join("\n"));
  console.log(JSON.stringify({
    budget, viewport: [width, height], total: cloud.total, loaded: cloud.loaded,
    first_drawn_s: firstDrawn, load_s: loaded,
    moving: { ...stats(timing.moving.frames), drawn: timing.moving.drawn },
    still: { ...stats(timing.still.frames), drawn: timing.still.drawn },
  }));
} finally {
  await browser.close();
}
