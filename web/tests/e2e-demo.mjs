// End-to-end check of the editor on the demo project (a reconstructed scan, with its cloud) in
// Debian's Chromium against a running `snapwright serve`.
// Usage: node e2e-demo.mjs URL SCREENSHOT_DIR
// Select a wall and its plane, drag a vertex in plane view and undo; delete the wall, pick its
// points (a segment with no polygon now) and sketch the wall again on that empty plane until the
// model closes; hinge a plane on an edge, flip a polygon (and see a flip refused), transform the
// building with the gizmo, split a segment; each step checked on the server and undone exactly.
import { mkdirSync } from "node:fs";
import { launchChromium } from "./lib/browser.mjs";
import { STEP_TIMEOUT, centroid, editorChecks, polygonOf, watchPage } from "./lib/editor.mjs";

const [url, shots] = process.argv.slice(2);
if (!url || !shots) {
  console.error("usage: node e2e-demo.mjs URL SCREENSHOT_DIR");
  process.exit(2);
}
mkdirSync(shots, { recursive: true });
const { server, expectServer, screenshot } = editorChecks(url, shots);
/** The toolbar's toggle posts the setting: wait until the server has it (on a loaded machine
 * the checkbox changes well before the reply). */
const snappingReaches = async (on) => {
  for (const deadline = Date.now() + STEP_TIMEOUT; (await server("/api/settings")).snapping !== on;) {
    if (Date.now() > deadline) throw new Error(`the snapping toggle did not reach the server (${on ? "on" : "off"})`);
    await new Promise((resolve) => setTimeout(resolve, 100));
  }
};
const expectedErrors = [/status of 4\d\d/]; // the browser logs the refused flip's answer
const lastOp = (h) => h.undo.at(-1)?.op;
const json = (value) => JSON.stringify(value);
/** The model as before, polygon for polygon (an undo must restore it exactly). */
/** The reconstruction leaves polygons unlabelled: walls and roofs by their planes' normals. */
const upness = (model, polygon) => Math.abs(model.planes.find((p) => p.id === polygon.plane).normal[2]);
const isWall = (model, polygon) => upness(model, polygon) < 0.1;
const isRoof = (model, polygon) => upness(model, polygon) > 0.1 && upness(model, polygon) < 0.99 &&
  Math.min(...polygon.vertices3d.map((p) => p[2])) > 1;
const samePolygons = (m, reference) => json(m.polygons.map((p) => [p.id, p.plane, p.outer, p.holes, p.parent])) ===
  json(reference.polygons.map((p) => [p.id, p.plane, p.outer, p.holes, p.parent]));

async function main() {
  const browser = await launchChromium();
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    const problems = [];
    watchPage(page, problems, expectedErrors);
    const hook = (name, ...args) => page.evaluate(([n, a]) => window.__snapwright[n](...a), [name, args]);
    const idle = () => hook("idle");
    const screenOf = (point) => hook("screenOf", point);
    const press = async (key) => { await page.keyboard.press(key); await idle(); };
    const click = async (point) => { await page.mouse.click(point.x, point.y); await idle(); };
    const drag = async (from, to) => {
      await page.mouse.move(from.x, from.y);
      await page.mouse.down();
      await page.mouse.move(to.x, to.y, { steps: 8 });
      await page.mouse.up();
      await idle();
    };

    await page.goto(url + "/", { waitUntil: "networkidle" });
    await page.waitForFunction(() => window.__snapwright !== undefined);
    await page.evaluate(() => window.__snapwright.ready);
    await page.waitForFunction(() => !window.__snapwright.cloud().loading, null, { timeout: 60_000 });
    await idle();
    const start = await server("/api/model");
    if (!start.closed) throw new Error("the demo model is not closed");
    const count = start.polygons.length;
    await screenshot(page, "demo-1-loaded");

    // the wall that faces the camera most: its centre shows that wall first
    let wall;
    for (const polygon of start.polygons.filter((p) => isWall(start, p))) {
      const center = await screenOf(centroid(polygon.vertices3d));
      if ((await hook("polygonsAt", center.x, center.y))[0] === polygon.id) { wall = polygon; break; }
    }
    if (!wall) throw new Error("no wall of the demo is in view");
    const wallCenter = await screenOf(centroid(wall.vertices3d));
    await click(wallCenter);
    await expectServer("the wall is selected", (m) => m.selection?.kind === "polygon" && m.selection.id === wall.id);
    if ((await screenshot(page, "demo-2-wall")).highlighted < 30) throw new Error("the selected wall is not highlighted");
    await page.keyboard.down("Shift");
    await click(wallCenter);
    await page.keyboard.up("Shift");
    await expectServer("Shift+click selected the wall's plane", (m) => m.selection?.kind === "plane" && m.selection.id === wall.plane);
    if ((await page.textContent("#prop-plane")) !== String(wall.plane)) throw new Error("the properties do not show the plane");

    // plane view of that plane; select the wall there and drag a corner: re-snapping keeps it closed
    await press("p");
    if ((await hook("planeView")) !== wall.plane) throw new Error("plane view is not on the wall's plane");
    await click(await screenOf(centroid(wall.vertices3d)));
    await expectServer("the wall is selected in plane view", (m) => m.selection?.kind === "polygon" && m.selection.id === wall.id);
    const corner = await screenOf(wall.vertices3d[0]);
    await drag(corner, { x: corner.x + 12, y: corner.y - 8 });
    await expectServer("the corner was dragged and the model is closed again", (m, h) =>
      lastOp(h) === "move_vertex" && m.closed && m.polygons.length === count);
    await screenshot(page, "demo-3-dragged");
    await press("Control+z");
    await expectServer("undo restored the wall exactly", (m) => samePolygons(m, start) && m.closed);
    await press("Escape");

    // delete the wall: its points are a segment with no polygon, in front of everything there
    await click(await screenOf(centroid(wall.vertices3d)));
    await press("Delete");
    // its windows and doors (children, and their reveals) go with it
    const byId = new Map(start.polygons.map((p) => [p.id, p]));
    const under = (p) => p.parent != null && (p.parent === wall.id || under(byId.get(p.parent)));
    const hosted = start.polygons.filter(under).length;
    await expectServer("the wall is deleted with its openings and the model open", (m, h) =>
      lastOp(h) === "delete_polygon" && !m.closed && m.polygons.length === count - 1 - hosted);
    const spot = await screenOf(centroid(wall.vertices3d));
    if ((await hook("segmentAt", spot.x, spot.y)) !== wall.segment) throw new Error("the wall's points are not pickable");
    await click(spot);
    await expectServer("a click on the points selected their segment", (m) => m.selection?.kind === "segment" && m.selection.id === wall.segment);
    if ((await screenshot(page, "demo-4-segment")).highlighted < 30) throw new Error("the selected segment's points are not highlighted");

    // sketch the wall again on the segment's (now empty) plane, corners a little off: snapping closes it
    await press("k");
    const middle = centroid(wall.vertices3d);
    for (const corner of wall.vertices3d) {
      await click(await screenOf(corner.map((c, i) => c + 0.04 * (middle[i] - c))));
    }
    await press("Enter");
    const sketched = await expectServer("the sketched wall closed the model again", (m, h) =>
      lastOp(h) === "sketch_polygon" && m.closed && m.polygons.length === count - hosted);
    const newWall = sketched.polygons.find((p) => !start.polygons.some((q) => q.id === p.id));
    await screenshot(page, "demo-5-resketched");

    // hinge a plane on the new wall's top edge through a point 1.5 m out from the wall: a canopy
    const select = async (polygon) => {
      // (a click on the spot of the last one would pick the polygon behind the selected one)
      if ((await server("/api/model")).selection?.id === polygon.id) return;
      await click(await screenOf(centroid(polygon.vertices3d)));
      await expectServer(`polygon ${polygon.id} is selected`, (m) => m.selection?.id === polygon.id);
    };
    await select(newWall);
    await press("h");
    const ring = newWall.vertices3d;
    const top = ring.map((_, k) => k).sort((a, b) =>
      ring[b][2] + ring[(b + 1) % ring.length][2] - ring[a][2] - ring[(a + 1) % ring.length][2])[0];
    const edgeMiddle = ring[top].map((c, i) => (c + ring[(top + 1) % ring.length][i]) / 2);
    await click(await screenOf(edgeMiddle));
    // out from the house: along the wall's normal, on the side away from the building's centre
    const normal = sketched.planes.find((p) => p.id === newWall.plane).normal;
    const house = centroid(start.polygons.flatMap((p) => p.vertices3d));
    const away = Math.sign(normal.reduce((s, x, i) => s + x * (middle[i] - house[i]), 0)) || 1;
    await click(await screenOf(edgeMiddle.map((c, i) => c + 1.5 * away * normal[i])));
    await expectServer("the hinged plane has its polygon", (m, h) => lastOp(h) === "sketch_plane" && m.polygons.length === count - hosted + 1);
    await screenshot(page, "demo-6-hinged");
    await press("Control+z");
    await expectServer("undo removed the hinged plane", (m) => m.polygons.length === count - hosted && m.closed);

    // flip: onto a roof's plane it moves; onto a perpendicular wall's it is refused with a reason
    const visible = [];
    for (const polygon of sketched.polygons) {
      const center = await screenOf(centroid(polygon.vertices3d));
      if ((await hook("polygonsAt", center.x, center.y))[0] === polygon.id) visible.push([polygon, center]);
    }
    const planeOf = (polygon) => sketched.planes.find((p) => p.id === polygon.plane);
    const cosine = (a, b) => Math.abs(planeOf(a).normal.reduce((s, x, i) => s + x * planeOf(b).normal[i], 0));
    const [roof, roofSpot] = visible.find(([p]) => isRoof(sketched, p)) ?? [];
    const [side, sideSpot] = visible.find(([p]) => p.id !== newWall.id && cosine(p, newWall) < 0.1) ?? [];
    if (!roof || !side) throw new Error("no roof or perpendicular wall is in view for the flips");
    await select(newWall);
    await press("l");
    await click(roofSpot);
    await expectServer("the wall flipped onto the roof's plane", (m, h) =>
      lastOp(h) === "flip_polygon" && polygonOf(m, newWall.id).plane === roof.plane);
    await screenshot(page, "demo-7-flipped");
    await press("Control+z");
    await expectServer("undo put the wall back", (m) => polygonOf(m, newWall.id).plane === newWall.plane && m.closed);
    await select(newWall);
    const beforeRefusal = await server("/api/model");
    await press("l");
    await click(sideSpot);
    await page.waitForFunction(() => /refused: .*perpendicular/.test(document.querySelector("#message")?.textContent ?? ""),
      null, { timeout: 15_000 }).catch(async () => {
      throw new Error(`flipping onto a perpendicular wall (${side.id}) was not refused clearly: ${await page.textContent("#message")}`);
    });
    await expectServer("the refused flip changed nothing", (m) => samePolygons(m, beforeRefusal));

    // transform with snapping off (the toolbar's toggle): the gizmo's centre handle drags the whole
    // building rigidly (with snapping on, the data would pull each wall back toward its points)
    await page.click("#snapping");
    await page.waitForFunction(() => !document.querySelector("#snapping").checked);
    await snappingReaches(false);
    const beforeMove = await server("/api/model");
    await select(newWall);
    await press("t");
    const pivot = await screenOf(centroid(newWall.vertices3d));
    await drag(pivot, { x: pivot.x + 40, y: pivot.y });
    const moved = await expectServer("the component was transformed", (m, h) => lastOp(h) === "transform_component");
    const shift = (id) => centroid(polygonOf(moved, id).vertices3d).map((c, i) => c - centroid(polygonOf(beforeMove, id).vertices3d)[i]);
    const wallShift = shift(newWall.id);
    if (Math.hypot(...wallShift) < 0.05) throw new Error("the gizmo drag did not move the wall");
    const others = moved.polygons.filter((p) => polygonOf(beforeMove, p.id)).map((p) => Math.hypot(...shift(p.id).map((c, i) => c - wallShift[i])));
    if (!moved.closed || Math.max(...others) > 1e-6) {
      throw new Error(`the building did not move as one (closed ${moved.closed}, wall by ${wallShift}, spreads ${others})`);
    }
    await screenshot(page, "demo-8-transformed");
    await press("Escape");
    await press("Control+z");
    await expectServer("undo put the building back", (m) => samePolygons(m, beforeMove));
    await page.click("#snapping");
    await page.waitForFunction(() => document.querySelector("#snapping").checked);
    await snappingReaches(true);

    // split the new wall's segment from the properties panel (k-means on the distance to its plane)
    await select(newWall);
    await page.click(`button[data-select="segment-${newWall.segment}"]`);
    await expectServer("the segment is selected from the properties", (m) => m.selection?.kind === "segment" && m.selection.id === newWall.segment);
    const beforeSplit = await server("/api/model");
    await page.click('button[data-action="split"]');
    await idle();
    await expectServer("the segment was split in two", (m, h) => lastOp(h) === "split_segment" && m.segments.length === beforeSplit.segments.length + 1);
    await screenshot(page, "demo-9-split");
    await press("Control+z");
    await expectServer("undo joined the segment again", (m) => samePolygons(m, beforeSplit) && m.segments.length === beforeSplit.segments.length);

    if (problems.length) throw new Error(problems.join("\n"));
    console.log("e2e demo: all steps passed");
  } finally {
    await browser.close();
  }
}

main().catch((error) => {
  console.error(`e2e demo failed: ${error.stack ?? error}`);
  process.exit(1);
});
