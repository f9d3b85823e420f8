// End-to-end check of modelling on a photo, in Debian's Chromium against `snapwright serve` on a
// project made from a synthetic photo network.
// Usage: node e2e-photo.mjs URL SCREENSHOT_DIR CASE_JSON
// CASE_JSON: {shot, sketch: [[x, y]] (corners a few px off the window's), pixels: [[x, y]] (the true
// corners' undistorted pixels), corners: [[x, y, z]] (the true window corners), diagonal}.
import { mkdirSync, readFileSync } from "node:fs";
import { launchChromium } from "./lib/browser.mjs";
import { editorChecks, watchPage } from "./lib/editor.mjs";

const [url, shots, caseFile] = process.argv.slice(2);
if (!url || !shots || !caseFile) {
  console.error("usage: node e2e-photo.mjs URL SCREENSHOT_DIR CASE_JSON");
  process.exit(2);
}
const task = JSON.parse(readFileSync(caseFile, "utf8"));
mkdirSync(shots, { recursive: true });
const { server, expectServer, screenshot } = editorChecks(url, shots);
const distance = (a, b) => Math.hypot(...a.map((value, i) => value - b[i]));

async function main() {
  const browser = await launchChromium();
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    const problems = [];
    watchPage(page, problems);
    const hook = (name, ...args) => page.evaluate(([n, a]) => window.__snapwright[n](...a), [name, args]);
    const idle = () => page.evaluate(() => window.__snapwright.idle());

    await page.goto(url + "/", { waitUntil: "networkidle" });
    await page.waitForFunction(() => window.__snapwright !== undefined);
    await page.evaluate(() => window.__snapwright.ready);
    await idle();
    const before = await server("/api/model");
    await screenshot(page, "1-loaded");

    // enter the shot from the picker: the flight ends exactly at the shot, the photo is shown
    await page.locator("#shot-picker").selectOption(String(task.shot));
    await page.waitForFunction((id) => window.__snapwright.shot() === id &&
      getComputedStyle(document.querySelector(".shot-photo")).display === "block" &&
      document.querySelector(".shot-photo").complete, task.shot, { timeout: 15_000 });
    await idle();
    // the 3D camera and the photo agree: the true corners land on their pixels of the photo
    for (let i = 0; i < task.corners.length; i++) {
      const seen = await hook("screenOf", task.corners[i]);
      const photo = await hook("clientOfPixel", task.pixels[i]);
      const off = distance([seen.x, seen.y], [photo.x, photo.y]);
      if (off > 0.5) throw new Error(`corner ${i}: the 3D view puts it ${off.toFixed(2)} px from the photo's`);
    }
    console.log("shot view: the camera matches the photo to 0.5 px");
    await page.locator("#shot-opacity").fill("0.6");
    await screenshot(page, "2-shot");

    // sketch the window: corners a few pixels off, clicked on the photo, Enter ends it
    await page.locator("#photo-sketch").click();
    for (const corner of task.sketch) {
      const { x, y } = await hook("clientOfPixel", corner);
      await page.mouse.click(x, y);
    }
    await page.keyboard.press("Enter");
    await page.waitForFunction(() => window.__snapwright.photoSketch().guidance !== null, null, { timeout: 15_000 });
    const sketch = await hook("photoSketch");
    if (!sketch.snapped.edges.every(Boolean)) throw new Error(`not every edge snapped: ${sketch.snapped.edges}`);
    const worstPixel = Math.max(...task.pixels.map((p) => Math.min(...sketch.snapped.corners.map((c) => distance(p, c)))));
    if (worstPixel > 2.5) throw new Error(`the snapped corners lie ${worstPixel.toFixed(2)} px from the window's`);
    console.log(`snapped: every edge, corners within ${worstPixel.toFixed(2)} px; guidance ${sketch.guidance.colour}: ${sketch.guidance.reason}`);
    if (sketch.guidance.colour !== "green" || !(await page.locator("#guidance.green").isVisible())) {
      throw new Error(`the guidance bar is not green: ${JSON.stringify(sketch.guidance)}`);
    }
    if (!sketch.candidates.length) throw new Error("no plane candidates are listed");
    await screenshot(page, "3-snapped");

    // create: a new polygon on the server whose corners are the window's within 0.5% of the diagonal
    await page.locator("#photo-create").click();
    await idle();
    const known = new Set(before.polygons.map((p) => p.id));
    const after = await expectServer("a new polygon from the photo", (m) => m.polygons.some((p) => !known.has(p.id)));
    const made = after.polygons.filter((p) => !known.has(p.id));
    if (made.length !== 1) throw new Error(`${made.length} new polygons`);
    const corners = made[0].vertices3d;
    if (corners.length !== task.corners.length) throw new Error(`the new polygon has ${corners.length} corners`);
    const worst = Math.max(...task.corners.map((t) => Math.min(...corners.map((c) => distance(t, c)))));
    if (worst > 0.005 * task.diagonal) {
      throw new Error(`its corners lie ${worst.toFixed(3)} m from the window's (diagonal ${task.diagonal.toFixed(2)} m)`);
    }
    console.log(`created polygon ${made[0].id}: corners within ${(100 * worst / task.diagonal).toFixed(2)}% of the diagonal`);
    if (after.polygons.length !== (await hook("model")).polygons.length) throw new Error("the page's model lags the server's");
    await screenshot(page, "4-created");

    // neighbour navigation, then back to the 3D view
    const neighbour = Number(await page.locator("#shot-neighbours button").first().getAttribute("data-shot"));
    await page.locator("#shot-neighbours button").first().click();
    await page.waitForFunction((id) => window.__snapwright.shot() === id, neighbour, { timeout: 15_000 });
    await page.locator("#shot-leave").click();
    await page.waitForFunction(() => window.__snapwright.shot() === null, null, { timeout: 15_000 });
    await idle();
    await screenshot(page, "5-back-in-3d");

    if (problems.length) throw new Error(problems.join("\n"));
    console.log("e2e photo: all steps passed");
  } finally {
    await browser.close();
  }
}

main().catch((error) => {
  console.error(error);
  process.exit(1);
});
