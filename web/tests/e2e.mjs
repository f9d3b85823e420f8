// End-to-end check of the editor in Debian's Chromium against a running `snapwright serve`.
// Usage: node e2e.mjs URL SCREENSHOT_DIR WALL_ID WINDOW_ID OTHER_WINDOW_ID CLOUD_FILE
// (two windows of that wall; CLOUD_FILE a small cloud to upload and reconstruct)
// Every step drives the page like a user (pointer, keyboard) and then checks the *server's* model.
import { mkdirSync } from "node:fs";
import { basename, extname } from "node:path";
import { launchChromium } from "./lib/browser.mjs";
import { STEP_TIMEOUT, centroid, editorChecks, planeCount, planePoint, polygonOf, watchPage, xy } from "./lib/editor.mjs";

const [url, shots, ...rest] = process.argv.slice(2);
const ids = rest.slice(0, 3);
const cloudFile = rest[3];
if (!url || !shots || ids.length !== 3 || !cloudFile || rest.length !== 4) {
  console.error("usage: node e2e.mjs URL SCREENSHOT_DIR WALL_ID WINDOW_ID OTHER_WINDOW_ID CLOUD_FILE");
  process.exit(2);
}
const [wall, windowId, otherWindow] = ids.map(Number);
const JOB_TIMEOUT = 60_000; // a reconstruction of the small test cloud takes a few seconds
/** Console errors a step provokes on purpose (e.g. the browser's note on a refused request). */
const expectedErrors = [];

mkdirSync(shots, { recursive: true });
const { server, expectServer, screenshot } = editorChecks(url, shots);

async function main() {
  const browser = await launchChromium();
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    const problems = [];
    watchPage(page, problems, expectedErrors);
    const idle = () => page.evaluate(() => window.__snapwright.idle());
    const screenOf = (point) => page.evaluate((p) => window.__snapwright.screenOf(p), point);
    const model = () => page.evaluate(() => window.__snapwright.model());

    await page.goto(url + "/", { waitUntil: "networkidle" });
    await page.waitForFunction(() => window.__snapwright !== undefined);
    await page.evaluate(() => window.__snapwright.ready);
    await idle();
    const start = await model();
    if (!polygonOf(start, wall) || !polygonOf(start, windowId)) throw new Error("the page's model lacks the wall or the window");
    await screenshot(page, "1-loaded");

    // select the wall by clicking its centroid (between the windows)
    const wallCenter = await screenOf(centroid(polygonOf(start, wall).vertices3d));
    await page.mouse.click(wallCenter.x, wallCenter.y);
    await idle();
    await expectServer("the wall is selected", (m) => m.selection?.kind === "polygon" && m.selection.id === wall);
    const selectedShot = await screenshot(page, "2-wall-selected");
    if (selectedShot.highlighted < 30) throw new Error("the selected wall is not highlighted");

    // the window sits behind its wall: a second click on the same spot picks it
    const windowCenter = await screenOf(centroid(polygonOf(start, windowId).vertices3d));
    await page.mouse.click(windowCenter.x, windowCenter.y);
    await idle();
    await page.mouse.click(windowCenter.x, windowCenter.y);
    await idle();
    await expectServer("the window is selected", (m) => m.selection?.id === windowId);

    // plane view on the window's plane, then drag its first vertex
    await page.keyboard.press("p");
    await idle();
    const planeView = await page.evaluate(() => window.__snapwright.planeView());
    if (planeView !== polygonOf(start, windowId).plane) throw new Error(`plane view shows plane ${planeView}`);
    await screenshot(page, "3-plane-view");
    const before = polygonOf(await model(), windowId).outer;
    const corner = await screenOf(polygonOf(await model(), windowId).vertices3d[0]);
    await page.mouse.move(corner.x, corner.y);
    await page.mouse.down();
    await page.mouse.move(corner.x + 15, corner.y - 10, { steps: 5 });
    await page.mouse.up();
    await idle();
    await expectServer("the window's vertex moved", (m, h) =>
      h.undo.at(-1)?.op === "move_vertex" && JSON.stringify(polygonOf(m, windowId).outer) !== JSON.stringify(before));
    await screenshot(page, "4-vertex-dragged");

    // right-click the top edge's middle adds a vertex there; right-click on that vertex removes it
    const ring = polygonOf(await model(), windowId).vertices3d;
    const middle = await screenOf(ring[2].map((c, i) => (c + ring[3][i]) / 2));
    await page.mouse.click(middle.x, middle.y, { button: "right" });
    await idle();
    await expectServer("right-click on an edge added a vertex", (m, h) =>
      h.undo.at(-1)?.op === "add_vertex" && polygonOf(m, windowId).outer.length === 5);
    await page.mouse.click(middle.x, middle.y, { button: "right" });
    await idle();
    await expectServer("right-click on the vertex removed it", (m, h) =>
      h.undo.at(-1)?.op === "remove_vertex" && polygonOf(m, windowId).outer.length === 4);

    // back to 3D, connect the (selected) window to the wall
    await page.keyboard.press("Escape");
    await page.keyboard.press("c");
    const wallAgain = await screenOf(centroid(polygonOf(await model(), wall).vertices3d));
    await page.mouse.click(wallAgain.x, wallAgain.y);
    await idle();
    const connected = (m) =>
      polygonOf(m, wall)?.holes.length === 1 && polygonOf(m, windowId)?.parent === wall &&
      m.polygons.filter((p) => p.side_of === windowId).length === 4;
    await expectServer("the window is connected: a hole in the wall and 4 side faces", connected);
    await screenshot(page, "5-connected");

    // undo and redo from the keyboard
    await page.keyboard.press("Control+z");
    await idle();
    await expectServer("undo removed the hole", (m) => polygonOf(m, wall)?.holes.length === 0);
    await screenshot(page, "6-undone");
    await page.keyboard.press("Control+Shift+z");
    await idle();
    await expectServer("redo restored the connection", connected);
    await screenshot(page, "7-redone");

    // sketch a rectangle on the other window's plane, beside that window (nothing there yet)
    const other = polygonOf(await model(), otherWindow);
    await page.mouse.click(...xy(await screenOf(centroid(other.vertices3d))));
    await idle();
    await page.mouse.click(...xy(await screenOf(centroid(other.vertices3d))));
    await idle();
    await expectServer("the other window is selected", (m) => m.selection?.id === otherWindow);
    await page.keyboard.press("p");
    await page.keyboard.press("k");
    await idle();
    const plane = (await model()).planes.find((p) => p.id === other.plane);
    const right = Math.max(...other.outer.map(([u]) => u));
    const onPlane = planeCount(await model(), plane.id);
    for (const [u, v] of [[right + 0.3, 1.0], [right + 1.0, 1.0], [right + 1.0, 1.8], [right + 0.3, 1.8]]) {
      await page.mouse.click(...xy(await screenOf(planePoint(plane, u, v))));
    }
    await page.keyboard.press("Enter");
    await idle();
    await expectServer("the sketched polygon is on the plane", (m, h) =>
      h.undo.at(-1)?.op === "sketch_polygon" && planeCount(m, plane.id) === onPlane + 1);
    await screenshot(page, "8-sketched");

    // drag the new rectangle (still in plane view) onto the window beside it: they merge into one
    const known = new Set(start.polygons.map((p) => p.id));
    const sketched = (await model()).polygons.find((p) => p.plane === plane.id && !known.has(p.id));
    const sketchedCenter = await screenOf(centroid(sketched.vertices3d));
    await page.mouse.click(sketchedCenter.x, sketchedCenter.y);
    await idle();
    await expectServer("the sketched polygon is selected", (m) => m.selection?.id === sketched.id);
    const target = await screenOf(centroid(other.vertices3d));
    await page.mouse.move(sketchedCenter.x, sketchedCenter.y);
    await page.mouse.down();
    await page.mouse.move(target.x, target.y, { steps: 8 });
    await page.mouse.up();
    await idle();
    await expectServer("dropping the rectangle on the window merged them", (m, h) =>
      h.undo.at(-1)?.op === "merge" && h.undo.at(-2)?.op === "move_polygon" && planeCount(m, plane.id) === onPlane &&
      !polygonOf(m, sketched.id));
    await screenshot(page, "8b-merged");

    await touchGestures(browser, problems);
    await timelineLists(page);
    await openCloud(page, model, idle);
    if (problems.length) throw new Error(problems.join("\n"));
    console.log("e2e: all steps passed");
  } finally {
    await browser.close();
  }
}

/** The timeline panel shows the edits made above from the server's log, newest first. */
async function timelineLists(page) {
  await page.waitForFunction(() => document.querySelectorAll("#timeline-list li[data-action='op']").length > 0,
    null, { timeout: STEP_TIMEOUT });
  const rows = await page.$$eval("#timeline-list li[data-id]", (items) => items.map((item) =>
    ({ id: Number(item.dataset.id), action: item.dataset.action, text: item.textContent })));
  for (const op of ["move_vertex", "add_vertex", "remove_vertex", "sketch_polygon"]) {
    if (!rows.some((row) => row.action === "op" && row.text.includes(op))) throw new Error(`the timeline lacks the ${op} edit`);
  }
  if (!rows.some((row) => row.action === "undo") || !rows.some((row) => row.action === "redo")) {
    throw new Error("the timeline lacks the undo or the redo");
  }
  if (!rows.every((row, i) => i === 0 || rows[i - 1].id > row.id)) throw new Error("the timeline is not newest first");
  if (!rows.every((row) => /^\d\d:\d\d:\d\d/.test(row.text))) throw new Error("a timeline entry lacks its time of day");
  const logged = new Set((await server("/api/log")).map((entry) => entry.id));
  if (!rows.every((row) => logged.has(row.id))) throw new Error("the timeline shows entries the server did not log");
  console.log(`timeline: ${rows.length} entries, newest ${rows[0].text}`);
}

/** "Open cloud…": a refused path shows the server's reason; an upload reconstructs with a
 * progress bar up to 100% and then the editor shows the new project's model. */
async function openCloud(page, model, idle) {
  await page.click("#open-cloud");
  await page.waitForSelector("#open-cloud-dialog[open]", { timeout: STEP_TIMEOUT });
  expectedErrors.push(/status of 403/);
  await page.fill("#cloud-path", "../outside.xyz");
  await page.click("#reconstruct-path");
  await page.waitForFunction(() => /403.*outside the data root/.test(document.querySelector("#job-message")?.textContent ?? ""),
    null, { timeout: STEP_TIMEOUT });
  const refusal = await page.textContent("#job-message");
  const status = await page.textContent("#message");
  if (status !== refusal) throw new Error(`the status bar does not show the refusal: ${status}`);

  const before = (await server("/api/projects")).current;
  await page.setInputFiles("#cloud-file", cloudFile);
  await page.click("#upload-cloud");
  const seen = new Set();
  const deadline = Date.now() + JOB_TIMEOUT;
  let job;
  while (Date.now() < deadline) {
    job = await page.evaluate(() => window.__snapwright.job());
    seen.add(Math.round(100 * job.fraction));
    if (job.state === "opened" || job.state === "failed") break;
    await new Promise((resolve) => setTimeout(resolve, 50));
  }
  if (job?.state !== "opened") throw new Error(`the upload's job did not open its project: ${JSON.stringify(job)}`);
  const [value, now, label] = await page.$eval("#job-progress", (bar) =>
    [bar.value, bar.getAttribute("aria-valuenow"), document.querySelector("#job-stage").textContent]);
  if (value !== 1 || now !== "100" || !label.startsWith("100%")) throw new Error(`the progress bar ended at ${value} (${label})`);

  const projects = await server("/api/projects");
  const stem = basename(cloudFile, extname(cloudFile));
  if (projects.current === before || !projects.current.startsWith(stem) || job.project !== projects.current) {
    throw new Error(`the server's project is ${projects.current} (was ${before}, job ${job.project})`);
  }
  const served = (await server("/api/model")).polygons.length;
  await page.waitForFunction((count) => window.__snapwright.model()?.polygons.length === count &&
    document.querySelector("#count")?.textContent === `${count} polygons`, served, { timeout: STEP_TIMEOUT });
  await page.click("#close-open-cloud");
  await idle();
  if ((await model()).polygons.length !== served) throw new Error("the editor's model is not the new project's");
  // the timeline starts over with the new project's log
  await page.waitForFunction(() => document.querySelector("#timeline-list li[data-action='create']") !== null &&
    document.querySelector("#timeline-list li[data-action='undo']") === null, null, { timeout: STEP_TIMEOUT });
  await screenshot(page, "11-opened-cloud");
  console.log(`open cloud: ${projects.current} with ${served} polygons; progress seen ${[...seen].sort((a, b) => a - b).join(", ")}%`);
}

/** With an emulated touch screen: a tap selects, a pinch zooms, two fingers pan. */
async function touchGestures(browser, problems) {
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 }, hasTouch: true });
  const page = await context.newPage();
  page.on("pageerror", (error) => problems.push(`touch page error: ${error.message}`));
  await page.goto(url + "/", { waitUntil: "networkidle" });
  await page.evaluate(() => window.__snapwright.ready);
  const idle = () => page.evaluate(() => window.__snapwright.idle());
  const camera = () => page.evaluate(() => window.__snapwright.camera());
  await server("/api/ops", { method: "POST", headers: { "Content-Type": "application/json" },
    body: JSON.stringify({ op: "select", kind: "polygon" }) });
  const model = await page.evaluate(() => window.__snapwright.model());
  const center = await page.evaluate((p) => window.__snapwright.screenOf(p), centroid(polygonOf(model, wall).vertices3d));
  await page.touchscreen.tap(center.x, center.y);
  await idle();
  await expectServer("a tap selected the wall", (m) => m.selection?.id === wall);
  if ((await screenshot(page, "9-tapped")).highlighted < 30) throw new Error("the tapped wall is not highlighted");

  const cdp = await context.newCDPSession(page);
  const touch = (type, points) => cdp.send("Input.dispatchTouchEvent",
    { type, touchPoints: points.map(([x, y], id) => ({ x, y, id })) });
  const gesture = async (from, step) => {
    await touch("touchStart", from);
    for (let i = 1; i <= 10; i++) await touch("touchMove", from.map(([x, y], f) => step(x, y, f, i)));
    await touch("touchEnd", []);
    await idle();
  };
  const distance = ({ position, target }) => Math.hypot(...position.map((p, i) => p - target[i]));
  const { x, y } = center;
  const before = await camera();
  await gesture([[x - 30, y], [x + 30, y]], (px, py, finger, i) => [px + (finger ? 4 : -4) * i, py]);
  const pinched = await camera();
  if (!(distance(pinched) < 0.9 * distance(before))) throw new Error("a pinch did not zoom in");
  await gesture([[x - 30, y], [x + 30, y]], (px, py, finger, i) => [px + 8 * i, py]);
  const panned = await camera();
  if (Math.hypot(...panned.target.map((t, i) => t - pinched.target[i])) < 0.05) throw new Error("two fingers did not pan");
  await screenshot(page, "10-pinched-and-panned");
  console.log(`touch: pinch ${distance(before).toFixed(1)} -> ${distance(pinched).toFixed(1)} m, pan moved the target`);
  await context.close();
}

main().catch((error) => {
  console.error(`e2e failed: ${error.stack ?? error}`);
  process.exit(1);
});
