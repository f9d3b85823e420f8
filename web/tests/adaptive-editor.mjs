// The editor's sun study in Debian's Chromium against a running `snapwright serve` (run by
// tests/test_shadows_adaptive.py): off by default; switched on for a southern-hemisphere noon the
// sun stands in the north, so the ground just south of the model (towards the camera) lies in its
// shadow and is darker than the ground as far to its west; the shadow survives an orbit (corner maps
// while moving, adaptive at rest) without WebGL errors; switched off the view is as before.
// Usage: node adaptive-editor.mjs URL
import { PNG } from "pngjs";
import { launchChromium } from "./lib/browser.mjs";
import { watchPage } from "./lib/editor.mjs";

const [url] = process.argv.slice(2);
if (!url) {
  console.error("usage: node adaptive-editor.mjs URL");
  process.exit(2);
}
const SYDNEY = { date: "2024-06-21", time: "01:55", lat: "-33.87", lon: "151.21" }; // about solar noon

function check(name, ok, detail) {
  console.log(`${ok ? "ok" : "FAIL"} ${name}: ${JSON.stringify(detail)}`);
  if (!ok) throw new Error(`check failed: ${name}`);
}

const browser = await launchChromium();
try {
  const page = await browser.newPage({ viewport: { width: 1100, height: 700 } });
  const problems = [];
  watchPage(page, problems);
  page.on("console", (message) => { if (/GL_INVALID|WebGL/.test(message.text())) problems.push(message.text()); });
  const idle = () => page.evaluate(() => window.__snapwright.idle());
  await page.goto(url + "/", { waitUntil: "networkidle" });
  await page.waitForFunction(() => window.__snapwright !== undefined);
  await page.evaluate(() => window.__snapwright.ready);
  await idle();
  const canvas = page.locator("#viewport canvas");
  const shot = async () => PNG.sync.read(await canvas.screenshot());
  /** Mean luminance of a 7 × 7 patch around a world point, 0..255. */
  const luminance = async (image, world) => {
    const box = await canvas.boundingBox();
    const { x, y } = await page.evaluate((p) => window.__snapwright.screenOf(p), world);
    let sum = 0, n = 0;
    for (let dy = -3; dy <= 3; dy++) for (let dx = -3; dx <= 3; dx++) {
      const i = 4 * (Math.round(y - box.y + dy) * image.width + Math.round(x - box.x + dx));
      sum += 0.3 * image.data[i] + 0.59 * image.data[i + 1] + 0.11 * image.data[i + 2];
      n++;
    }
    return sum / n;
  };

  check("the sun study starts off", !(await page.isChecked("#sunstudy input[name=on]")), {});
  const before = await shot();
  await page.fill("#sunstudy input[name=date]", SYDNEY.date);
  await page.fill("#sunstudy input[name=time]", SYDNEY.time);
  await page.fill("#sunstudy input[name=lat]", SYDNEY.lat);
  await page.fill("#sunstudy input[name=lon]", SYDNEY.lon);
  await page.check("#sunstudy input[name=on]");
  await idle();
  await page.waitForTimeout(500); // the settle timer, then the accurate frame
  await idle();

  const model = await page.evaluate(() => window.__snapwright.model());
  const points = model.polygons.flatMap((p) => p.vertices3d);
  const low = [0, 1, 2].map((k) => Math.min(...points.map((p) => p[k])));
  const high = [0, 1, 2].map((k) => Math.max(...points.map((p) => p[k])));
  const centre = [0, 1].map((k) => (low[k] + high[k]) / 2);
  const height = high[2] - low[2];
  const south = [centre[0], low[1] - 0.4 * height, low[2]];
  const west = [low[0] - 0.4 * height, centre[1], low[2]];
  const lit = await shot();
  const shadowed = { south: await luminance(lit, south), west: await luminance(lit, west) };
  check("the ground south of the model is in its shadow, the ground west of it is not", shadowed.south < 0.9 * shadowed.west, shadowed);

  await page.evaluate(() => window.__snapwright.orbit(0.15));
  await idle();
  await page.waitForTimeout(500);
  await idle();
  const orbited = await shot();
  const after = { south: await luminance(orbited, south), west: await luminance(orbited, west) };
  check("after an orbit the accurate shadow is back", after.south < 0.9 * after.west, after);
  await page.evaluate(() => window.__snapwright.orbit(-0.15));

  await page.uncheck("#sunstudy input[name=on]");
  await idle();
  await page.waitForTimeout(500);
  await idle();
  const off = await shot();
  let changed = 0;
  for (let i = 0; i < off.data.length; i += 4) if (Math.abs(off.data[i] - before.data[i]) > 8) changed++;
  check("switched off, the view is as before", changed < 0.01 * off.width * off.height, { changed });
  check("no page or WebGL errors", problems.length === 0, problems.slice(0, 5));
  console.log("sun study: all checks passed");
} catch (error) {
  console.log(String(error.stack ?? error));
  process.exitCode = 1;
} finally {
  await browser.close();
}
