// End-to-end check of multi-shot modelling on photos (thesis 6.4.1, 6.5.2, 6.5.3, 6.6.1, 6.6.3), in
// Debian's Chromium against `snapwright serve` on a project made from a synthetic photo network:
// the LSD overlay; a window no segment fits sketched in shot A (red), placed by hand in its
// neighbour B (yellow), the suggestions of D skipped, one of C's picked (green), created by DLT; a
// vertex of the new polygon refined in A; another window of its wall sketched on its plane; a window
// sketched by touch; another project opened (the Photos panel goes with its photos).
// Usage: node e2e-photo-multi.mjs URL SCREENSHOT_DIR CASE_JSON
// CASE_JSON: {window: [[x, y, z]] (the true window corners), shots: {A, B, C, D}, pixels: {shot: [[x, y]]}
// (the true corners' undistorted pixels in each shot that sees the window), sketch_a, sketch_b
// (corners a few px off; B's from another start), beside: {window, shot, pixels, sketch} (a window
// of the same wall, in a shot that sees it), touch: {shot, pixels, sketch} (a window with a
// plane), diagonal (of the truth), cloud (a cloud without photos, under the data root)}.
import { mkdirSync, readFileSync } from "node:fs";
import { launchChromium } from "./lib/browser.mjs";
import { editorChecks, STEP_TIMEOUT, watchPage } from "./lib/editor.mjs";

const [url, shots, caseFile] = process.argv.slice(2);
if (!url || !shots || !caseFile) {
  console.error("usage: node e2e-photo-multi.mjs URL SCREENSHOT_DIR CASE_JSON");
  process.exit(2);
}
const task = JSON.parse(readFileSync(caseFile, "utf8"));
mkdirSync(shots, { recursive: true });
const { server, expectServer, screenshot } = editorChecks(url, shots);
const distance = (a, b) => Math.hypot(...a.map((value, i) => value - b[i]));
/** The largest distance between corresponding corners. */
const worstPair = (a, b) => Math.max(...a.map((p, i) => distance(p, b[i])));
/** The largest distance of a true corner from its nearest corner of `made`. */
const worstNearest = (truth, made) => Math.max(...truth.map((t) => Math.min(...made.map((c) => distance(t, c)))));
const { A, B, C, D } = task.shots;
const pixelsIn = (shot) => task.pixels[String(shot)];

async function main() {
  const browser = await launchChromium();
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 }, hasTouch: true });
    const problems = [];
    watchPage(page, problems);
    const hook = (name, ...args) => page.evaluate(([n, a]) => window.__snapwright[n](...a), [name, args]);
    const idle = () => page.evaluate(() => window.__snapwright.idle());
    const sketchState = () => hook("photoSketch");
    const until = (what, check, arg) => page.waitForFunction(check, arg, { timeout: STEP_TIMEOUT })
      .catch(async () => { throw new Error(`${what}; the sketch: ${JSON.stringify(await sketchState())}`); });
    const clickPixels = async (pixels) => {
      for (const pixel of pixels) {
        const { x, y } = await hook("clientOfPixel", pixel);
        await page.mouse.click(x, y);
      }
    };
    /** Wait until `shot` is shown (the flight landed, the photo loaded) and no suggestion is being
     * asked for. */
    const landed = async (shot) => {
      await until(`shot ${shot} shown`, (id) => window.__snapwright.shot() === id &&
        getComputedStyle(document.querySelector(".shot-photo")).display === "block" &&
        document.querySelector(".shot-photo").complete && !window.__snapwright.photoSketch().suggesting, shot);
      await idle();
    };
    /** Fly to `shot` from the picker. */
    const enter = async (shot) => {
      await page.locator("#shot-picker").selectOption(String(shot));
      await landed(shot);
    };

    await page.goto(url + "/", { waitUntil: "networkidle" });
    await page.waitForFunction(() => window.__snapwright !== undefined);
    await page.evaluate(() => window.__snapwright.ready);
    await idle();
    const before = await server("/api/model");

    // the LSD overlay: on draws the shot's segments over the photo, off removes them
    await enter(A);
    const segments = (await server(`/api/shots/${A}/segments`)).segments.length;
    await page.locator("#shot-lines").check();
    await until("the line segments drawn", (count) =>
      Number(document.querySelector(".shot-lines")?.dataset.count) === count, segments);
    await screenshot(page, "1-lines");
    await page.locator("#shot-lines").uncheck();
    await until("the line segments gone", () => document.querySelector(".shot-lines") === null);
    console.log(`LSD overlay: ${segments} segments drawn and removed`);

    // A: the window sketched and snapped; no segment fits it: red
    await page.locator("#photo-sketch").click();
    await clickPixels(task.sketch_a);
    await page.keyboard.press("Enter");
    await until("the sketch placed in A", () => window.__snapwright.photoSketch().views.length === 1 &&
      window.__snapwright.photoSketch().guidance !== null);
    let sketch = await sketchState();
    if (sketch.guidance.colour !== "red") throw new Error(`the guidance in A is not red: ${JSON.stringify(sketch.guidance)}`);
    console.log(`A = shot ${A}: red (${sketch.guidance.reason})`);

    // B, a neighbour, reached by a flight: the camera passes between the two shots' positions;
    // whatever is suggested there is skipped; the window clicked by hand from another corner
    const flight = await page.evaluate(async (id) => {
      const samples = [window.__snapwright.camera().position];
      document.querySelector(`#shot-neighbours button[data-shot="${id}"]`).click();
      const began = performance.now();
      while (performance.now() - began < 1500) {
        await new Promise((resolve) => requestAnimationFrame(resolve));
        samples.push(window.__snapwright.camera().position);
      }
      return samples;
    }, B);
    const [from, to] = [flight[0], flight.at(-1)];
    const between = flight.filter((p) => distance(p, from) > 0.02 * distance(from, to) && distance(p, to) > 0.02 * distance(from, to));
    if (!between.length) throw new Error(`no flight from shot ${A} to ${B}: ${flight.length} camera samples, none between`);
    await landed(B);
    console.log(`flight ${A} -> ${B}: ${between.length} of ${flight.length} frames on the way`);
    sketch = await sketchState();
    if (sketch.suggestions.length) await page.locator("#photo-skip").click();
    await until("B ready for a sketch by hand", () => window.__snapwright.photoSketch().skipped);
    await clickPixels(task.sketch_b);
    await page.keyboard.press("Enter");
    await until("the polygon placed in B: yellow", () => window.__snapwright.photoSketch().views.length === 2 &&
      window.__snapwright.photoSketch().guidance?.colour === "yellow");
    sketch = await sketchState();
    const orderError = worstPair(sketch.views[1].corners, pixelsIn(B));
    if (orderError > 8) throw new Error(`B's corners are not in A's order: ${orderError.toFixed(1)} px off`);
    console.log(`B = shot ${B}: by hand, reordered to A's corners (within ${orderError.toFixed(1)} px): yellow`);

    // D: suggestions shown, skipped with X: nothing placed there, still yellow
    await enter(D);
    sketch = await sketchState();
    if (!sketch.suggestions.length) throw new Error(`no suggestions in shot ${D}`);
    await screenshot(page, "2-suggestions");
    await page.keyboard.press("x");
    await until("D's suggestions skipped", () => window.__snapwright.photoSketch().suggestions.length === 0 &&
      document.querySelectorAll(".shot-suggestion").length === 0);
    sketch = await sketchState();
    if (sketch.views.length !== 2 || sketch.guidance.colour !== "yellow") throw new Error("skipping changed the placements");
    console.log(`D = shot ${D}: ${(await sketchState()).suggestions.length} left after skipping; still yellow`);

    // C: the suggestion on the window picked with one click: three shots, green
    await enter(C);
    sketch = await sketchState();
    const errors = sketch.suggestions.map((s) => worstPair(s.corners, pixelsIn(C)));
    const best = errors.indexOf(Math.min(...errors));
    if (best < 0 || errors[best] > 8) throw new Error(`no suggestion in shot ${C} on the window: ${errors}`);
    const picked = sketch.suggestions[best].corners;
    const centre = picked.reduce(([x, y], [u, v]) => [x + u / picked.length, y + v / picked.length], [0, 0]);
    const { x, y } = await hook("clientOfPixel", centre);
    await page.mouse.click(x, y);
    await until("the suggestion picked: green", () => window.__snapwright.photoSketch().views.length === 3 &&
      window.__snapwright.photoSketch().guidance?.colour === "green");
    if (!(await page.locator("#guidance.green").isVisible())) throw new Error("the guidance bar is not green");
    console.log(`C = shot ${C}: suggestion ${best + 1} of ${errors.length} picked (${errors[best].toFixed(1)} px from the ` +
      `window): green`);
    await screenshot(page, "3-green");

    // create: DLT over the three placements, corners within 1% of the diagonal of the window's
    await page.locator("#photo-create").click();
    await idle();
    const known = new Set(before.polygons.map((p) => p.id));
    let model = await expectServer("a new polygon from three shots", (m) => m.polygons.some((p) => !known.has(p.id)));
    const made = model.polygons.filter((p) => !known.has(p.id));
    if (made.length !== 1 || made[0].vertices3d.length !== 4) throw new Error(`made ${JSON.stringify(made)}`);
    const worst = worstNearest(task.window, made[0].vertices3d);
    if (worst > 0.01 * task.diagonal) throw new Error(`its corners lie ${worst.toFixed(3)} m from the window's`);
    console.log(`created polygon ${made[0].id} by DLT: corners within ${(100 * worst / task.diagonal).toFixed(2)}% of the diagonal`);
    await screenshot(page, "4-created");

    // refinement in A, where the window is largest: a vertex of the polygon (triangulated, now
    // reprojected there) dragged 9 px off and released snaps back onto the photo's edges
    await enter(A);
    const polygon = made[0].id;
    await page.locator(`#outliner [data-polygon="${polygon}"] > span`).click();
    await until("handles on the selected polygon", () => document.querySelectorAll(".shot-refine-handle").length === 4);
    const vertexBefore = made[0].vertices3d[0];
    const start = await hook("screenOf", vertexBefore);
    const [o, e] = [await hook("clientOfPixel", [0, 0]), await hook("clientOfPixel", [100, 0])];
    const scale = (e.x - o.x) / 100; // CSS px per photo px
    const off = [7 * scale, -6 * scale];
    await page.mouse.move(start.x, start.y);
    await page.mouse.down();
    await page.mouse.move(start.x + off[0] / 2, start.y + off[1] / 2, { steps: 3 });
    await page.mouse.move(start.x + off[0], start.y + off[1], { steps: 3 });
    await page.mouse.up();
    await idle();
    model = await expectServer("the vertex moved", (m, history) => history.undo.at(-1)?.op === "move_vertex");
    const moved = model.polygons.find((p) => p.id === polygon);
    const after = await hook("screenOf", moved.vertices3d[0]);
    const fromStart = distance([after.x, after.y], [start.x, start.y]) / scale;
    const fromDrop = distance([after.x, after.y], [start.x + off[0], start.y + off[1]]) / scale;
    if (fromStart > 2.5 || fromDrop < 6) {
      throw new Error(`the refined vertex lies ${fromStart.toFixed(1)} px from where it was and ${fromDrop.toFixed(1)} px ` +
        `from where it was dropped: not snapped back to the edges (${await page.locator("#message").textContent()})`);
    }
    const refined = worstNearest(task.window, moved.vertices3d);
    if (refined > 0.01 * task.diagonal) throw new Error(`after refining, a corner lies ${refined.toFixed(3)} m off`);
    console.log(`refined vertex 0 in shot ${A}: dropped 9.2 px off, snapped back to ${fromStart.toFixed(1)} px from where it was`);
    await screenshot(page, "5-refined");

    // another window of the same wall, sketched in another shot on the refined polygon's plane
    // (6.4.3): green at once, and the new polygon lies on that plane
    await enter(task.beside.shot);
    await page.locator("#photo-sketch-plane").click();
    await clickPixels(task.beside.sketch);
    await page.keyboard.press("Enter");
    await until("the sketch on the existing plane", () => window.__snapwright.photoSketch().guidance !== null);
    sketch = await sketchState();
    if (sketch.guidance.colour !== "green" || sketch.plane !== moved.plane) {
      throw new Error(`on plane ${sketch.plane} (the polygon's: ${moved.plane}): ${JSON.stringify(sketch.guidance)}`);
    }
    const knownNow = new Set(model.polygons.map((p) => p.id));
    await page.locator("#photo-create").click();
    await idle();
    model = await expectServer("a polygon on the existing plane", (m) => m.polygons.some((p) => !knownNow.has(p.id)));
    const beside = model.polygons.find((p) => !knownNow.has(p.id));
    const besideError = worstNearest(task.beside.window, beside.vertices3d);
    // the edit's snapping may give it a plane of its own: the same plane, by its normal and offset
    const [mine, theirs] = [beside.plane, moved.plane].map((id) => model.planes.find((plane) => plane.id === id));
    const turned = Math.acos(Math.min(1, Math.abs(mine.normal.reduce((sum, x, i) => sum + x * theirs.normal[i], 0))));
    const apart = Math.max(...beside.vertices3d.map((c) =>
      Math.abs(c.reduce((sum, x, i) => sum + x * theirs.normal[i], 0) - theirs.offset)));
    if (turned > 0.01 || apart > 0.002 * task.diagonal || besideError > 0.01 * task.diagonal) {
      throw new Error(`the window beside: plane ${beside.plane} turned ${turned.toFixed(3)} rad, ${apart.toFixed(3)} m off ` +
        `the polygon's plane; corners ${besideError.toFixed(3)} m off`);
    }
    console.log(`the window beside (shot ${task.beside.shot}) on polygon ${polygon}'s plane: green at once ` +
      `(${sketch.guidance.reason}), ${apart.toFixed(4)} m off that plane, corners within ` +
      `${(100 * besideError / task.diagonal).toFixed(2)}% of the diagonal`);
    await screenshot(page, "6-beside");

    // touch: a window with a plane sketched by tapping its corners and the snap button
    await page.evaluate(() => window.addEventListener("pointerdown", (event) => {
      window.__pointerTypes = [...(window.__pointerTypes ?? []), event.pointerType];
    }, { capture: true }));
    await enter(task.touch.shot);
    await page.locator("#photo-sketch").tap();
    for (const corner of task.touch.sketch) {
      const { x: tx, y: ty } = await hook("clientOfPixel", corner);
      await page.touchscreen.tap(tx, ty);
      await page.waitForTimeout(450); // taps further apart than a double tap
    }
    const tapped = await sketchState();
    if (tapped.corners.length !== 4) throw new Error(`${tapped.corners.length} corners tapped`);
    await page.locator("#photo-finish").tap();
    await until("the touch sketch snapped", () => window.__snapwright.photoSketch().guidance !== null);
    sketch = await sketchState();
    const types = await page.evaluate(() => window.__pointerTypes);
    if (types.filter((type) => type === "touch").length < 4) throw new Error(`pointer types ${types}`);
    const touchError = worstNearest(task.touch.pixels, sketch.snapped.corners);
    if (!sketch.snapped.edges.every(Boolean) || touchError > 2.5 || sketch.guidance.colour !== "green") {
      throw new Error(`the touch sketch: edges ${sketch.snapped.edges}, ${touchError.toFixed(1)} px, ${sketch.guidance.colour}`);
    }
    console.log(`touch: 4 corners tapped, every edge snapped, corners within ${touchError.toFixed(2)} px; green`);
    await screenshot(page, "7-touch");
    await page.locator("#photo-cancel").tap();
    await page.locator("#shot-leave").click();
    await until("back in 3D", () => window.__snapwright.shot() === null);
    await idle();
    await screenshot(page, "8-back-in-3d");

    // another project opened (a cloud reconstructed without photos): the Photos panel goes
    await enter(A);
    await page.click("#open-cloud");
    await page.fill("#cloud-path", task.cloud);
    await page.click("#reconstruct-path");
    await page.waitForFunction(() => ["opened", "failed"].includes(window.__snapwright.job()?.state), null, { timeout: 90_000 });
    const job = await page.evaluate(() => window.__snapwright.job());
    if (job.state !== "opened") throw new Error(`the reconstruction did not open: ${JSON.stringify(job)}`);
    await page.click("#close-open-cloud");
    await until("the Photos panel gone", () => document.querySelector("#photos") === null && window.__snapwright.shot() === null);
    console.log(`opened ${job.project}: no photos, no Photos panel, the 3D view`);

    if (problems.length) throw new Error(problems.join("\n"));
    console.log("e2e photo multi: all steps passed");
  } finally {
    await browser.close();
  }
}

main().catch((error) => {
  console.error(error);
  process.exit(1);
});
