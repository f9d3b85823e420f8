// What the editor's end-to-end scripts share: the server's API, polling it until a check holds,
// screenshots checked for content, and the geometry of the model's JSON.
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { PNG } from "pngjs";

export const STEP_TIMEOUT = 15_000;
const BACKGROUND = [0x2b, 0x30, 0x36]; // the viewport's clear colour
const SELECTED_OUTLINE = [0xff, 0x7a, 0x00];

export const polygonOf = (model, id) => model.polygons.find((p) => p.id === id);
export const centroid = (points) => points.reduce((sum, p) => sum.map((s, i) => s + p[i] / points.length), [0, 0, 0]);
export const planePoint = (plane, u, v) => plane.origin.map((o, i) => o + u * plane.u[i] + v * plane.v[i]);
export const planeCount = (model, plane) => model.polygons.filter((p) => p.plane === plane).length;
export const xy = ({ x, y }) => [x, y];
const near = (pixel, color, tolerance) => color.every((c, i) => Math.abs(pixel[i] - c) <= tolerance);

/** The checks of one script against the server at `url`, screenshots into `shots`. */
export function editorChecks(url, shots) {
  async function server(path, init) {
    const reply = await fetch(url + path, init);
    if (!reply.ok) throw new Error(`${path}: ${reply.status} ${await reply.text()}`);
    return reply.json();
  }

  /** Poll the server until `check(model, history)` holds; fail with `what` otherwise. */
  async function expectServer(what, check) {
    const deadline = Date.now() + STEP_TIMEOUT;
    let model, history;
    while (Date.now() < deadline) {
      [model, history] = await Promise.all([server("/api/model"), server("/api/history")]);
      if (check(model, history)) return model;
      await new Promise((resolve) => setTimeout(resolve, 100));
    }
    throw new Error(`server: ${what} (last selection ${JSON.stringify(model?.selection)}, last op ${history?.undo.at(-1)?.op})`);
  }

  /** Screenshot the viewport; fail if it is blank, and count pixels of the selection's outline colour. */
  async function screenshot(page, name) {
    const path = join(shots, `${name}.png`);
    await page.locator("#viewport").screenshot({ path });
    const png = PNG.sync.read(readFileSync(path));
    let drawn = 0, highlighted = 0;
    for (let i = 0; i < png.data.length; i += 4) {
      const pixel = png.data.subarray(i, i + 3);
      if (!near(pixel, BACKGROUND, 12)) drawn++;
      if (near(pixel, SELECTED_OUTLINE, 60)) highlighted++;
    }
    const fraction = drawn / (png.width * png.height);
    if (fraction < 0.02) throw new Error(`${name}: the viewport looks blank (${(100 * fraction).toFixed(2)}% drawn)`);
    console.log(`screenshot ${name}: ${(100 * fraction).toFixed(1)}% drawn, ${highlighted} highlight pixels`);
    return { fraction, highlighted };
  }

  return { server, expectServer, screenshot };
}

/** Page errors and unexpected console errors of `page`, collected into `problems`. */
export function watchPage(page, problems, expectedErrors = []) {
  page.on("pageerror", (error) => problems.push(`page error: ${error.message}`));
  page.on("console", (message) => {
    if (message.type() === "error" && !expectedErrors.some((pattern) => pattern.test(message.text()))) {
      problems.push(`console: ${message.text()}`);
    }
  });
}
