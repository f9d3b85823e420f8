// End-to-end check of texturing in the editor (issue 11), in Debian's Chromium against `snapwright
// serve` on a project made from a synthetic photo network: texture a facade polygon from the
// properties panel, see the texture and then the source mask on the canvas, brush a stroke from a
// chosen shot in the 3D view (mouse) and another from the shot looked at in the shot view (touch),
// undo and redo; "Texture all" refused (its reason shown) and then done; label colours again, with
// every texture gone from the GPU.
// Usage: node e2e-texture.mjs URL SCREENSHOT_DIR CASE_JSON
// CASE_JSON: {polygon, texels (per metre), radius (m), samples: [[x, y, z]] (inside the polygon, away
// from its edges), stroke / shot_stroke: [[x, y, z]] (two strokes across it), candidates: [shot ids
// that see the whole first stroke], shot_candidates: [... the second stroke]}.
import { mkdirSync, readFileSync } from "node:fs";
import { join } from "node:path";
import { PNG } from "pngjs";
import { launchChromium } from "./lib/browser.mjs";
import { editorChecks, watchPage } from "./lib/editor.mjs";

const [url, shots, caseFile] = process.argv.slice(2);
if (!url || !shots || !caseFile) {
  console.error("usage: node e2e-texture.mjs URL SCREENSHOT_DIR CASE_JSON");
  process.exit(2);
}
const task = JSON.parse(readFileSync(caseFile, "utf8"));
mkdirSync(shots, { recursive: true });
const { server, expectServer, screenshot } = editorChecks(url, shots);
const recordOf = (model) => model.textures?.find((record) => record.polygon === task.polygon);
const same = (a, b, tolerance) => a.every((value, i) => Math.abs(value - b[i]) <= tolerance);
const mean = (values) => values.reduce((sum, x) => sum + x, 0) / values.length;
const luminance = ([r, g, b]) => 0.299 * r + 0.587 * g + 0.114 * b;

/** Pearson correlation of two equally long lists. */
function correlation(a, b) {
  const [ma, mb] = [mean(a), mean(b)];
  let ab = 0, aa = 0, bb = 0;
  a.forEach((x, i) => { ab += (x - ma) * (b[i] - mb); aa += (x - ma) ** 2; bb += (b[i] - mb) ** 2; });
  return ab / Math.sqrt(aa * bb);
}

/** The texel of a texture record under a world point (the server's contract: row 0 at V = 0). */
function texelOf(record, point) {
  const along = (axis) => point.reduce((sum, x, i) => sum + (x - record.origin[i]) * axis[i], 0);
  return [Math.floor(along(record.u) * record.texels_per_metre), Math.floor(along(record.v) * record.texels_per_metre)];
}

/** How many pixels differ clearly between two screenshots of one size. */
function changedPixels(a, b) {
  let count = 0;
  for (let i = 0; i < a.data.length; i += 4) {
    if (Math.max(...[0, 1, 2].map((k) => Math.abs(a.data[i + k] - b.data[i + k]))) > 40) count++;
  }
  return count;
}

const pixel = (png, [x, y]) => {
  const i = 4 * (Math.round(y) * png.width + Math.round(x));
  return [png.data[i], png.data[i + 1], png.data[i + 2]];
};

async function main() {
  const browser = await launchChromium();
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 }, hasTouch: true });
    const problems = [];
    watchPage(page, problems, [/status of 422/]); // the refused "Texture all" below
    const screenOf = (points) => page.evaluate((ps) => ps.map((p) => window.__snapwright.screenOf(p)), points);
    const texturing = (name) => page.evaluate((n) => window.__snapwrightTexture[n](), name);
    const idle = () => page.evaluate(() => window.__snapwright.idle());
    const image = async (kind, record) => {
      const reply = await fetch(`${url}/api/textures/${task.polygon}/${kind}?version=${record.version}`);
      if (!reply.ok) throw new Error(`${kind} of version ${record.version}: ${reply.status} ${await reply.text()}`);
      return PNG.sync.read(Buffer.from(await reply.arrayBuffer()));
    };
    /** Screenshot the viewport into `name`.png; the colours at world points, as drawn. */
    const drawn = async (name, points) => {
      await idle();
      await screenshot(page, name);
      const png = PNG.sync.read(readFileSync(join(shots, `${name}.png`)));
      const box = await page.locator("#viewport").boundingBox();
      return (await screenOf(points)).map(({ x, y }) => pixel(png, [x - box.x, y - box.y]));
    };
    /** Wait until the page shows the current version of the polygon's texture in `kind`, drawn (so uploaded). */
    const shows = async (version, kind) => {
      await page.waitForFunction(([id, v, k]) => {
        const shown = window.__snapwrightTexture.shown()[id];
        return window.__snapwrightTexture.settled() && shown?.version === v && shown.kind === k;
      }, [task.polygon, version, kind], { timeout: 40_000 });   // an upload under SwiftShader on a loaded machine is slow
      await idle();
    };
    /** The fraction of mask texels within `radius` of the stroke that hold `colour`. */
    const strokeShare = (mask, record, stroke, colour) => {
      const t = record.texels_per_metre, reach = 0.7 * task.radius * t;
      let hits = 0, total = 0;
      for (const point of stroke) {
        const [ci, cj] = texelOf(record, point);
        for (let j = Math.floor(cj - reach); j <= cj + reach; j++) {
          for (let i = Math.floor(ci - reach); i <= ci + reach; i++) {
            if ((i + 0.5 - ci) ** 2 + (j + 0.5 - cj) ** 2 > reach ** 2 || i < 0 || j < 0 || i >= mask.width || j >= mask.height) continue;
            total++;
            if (same(pixel(mask, [i, j]), colour, 0)) hits++;
          }
        }
      }
      return hits / total;
    };

    await page.goto(url + "/", { waitUntil: "networkidle" });
    await page.waitForFunction(() => window.__snapwright !== undefined && window.__snapwrightTexture !== undefined);
    await page.evaluate(() => window.__snapwright.ready);
    await idle();
    await screenshot(page, "1-loaded");
    const gpuBaseline = await texturing("gpuTextures");
    // the faces alone: the cloud's points on the wall show through it and would speckle the colours sampled
    await page.selectOption('select[aria-label="cloud colouring"]', "hidden");
    if (await page.evaluate(() => window.__snapwright.cloudVisible())) {
      throw new Error("the cloud is still drawn after choosing cloud: hidden");
    }

    // select the facade polygon in the outliner and look at it head-on (plane view)
    await page.locator(`#outliner li[data-polygon="${task.polygon}"] > span`).click();
    await expectServer("the facade polygon is selected", (m) => m.selection?.kind === "polygon" && m.selection.id === task.polygon);
    await page.locator('#properties [data-action="plane view"]').click();
    await page.waitForFunction(() => window.__snapwright.planeView() !== null);
    const labelColours = await drawn("2-labels", task.samples);

    // texture it from the properties panel: busy while the server works, then its texture on the canvas
    await page.locator("#texels-per-metre").fill(String(task.texels));
    // the server's job streams its stages to the panel while it works: record every text the panel
    // shows (a job on a fast machine passes its stages quicker than any polling would see)
    await page.evaluate(() => {
      const panel = document.querySelector("#texture-busy");
      window.__textureBusyTexts = [];
      window.__textureBusyShown = false;
      new MutationObserver(() => {
        if (!panel.hidden) window.__textureBusyShown = true;
        window.__textureBusyTexts.push(panel.textContent);
      }).observe(panel, { subtree: true, childList: true, characterData: true, attributes: true });
    });
    const clicked = Date.now();
    await page.locator('#properties [data-action="texture"]').click();
    await page.waitForFunction(() => window.__textureBusyShown && document.querySelector("#texture-busy").hidden, null, { timeout: 60_000 });
    const busy = await page.evaluate(() => window.__textureBusyShown);
    const stages = new Set((await page.evaluate(() => window.__textureBusyTexts)).map((text) => text.split(": ")[1]?.split(",")[0]));
    const textured = await expectServer("the polygon has a texture", (m) => recordOf(m) !== undefined);
    const record = recordOf(textured);
    if (!busy) throw new Error("the panel showed no busy state while texturing");
    if (![...stages].some((stage) => ["visibility", "sampling", "blending"].includes(stage))) {
      throw new Error(`the panel showed none of the server's stages: ${JSON.stringify(await page.evaluate(() => window.__textureBusyTexts))}`);
    }
    console.log(`texturing stages shown: ${[...stages].join(", ")}`);
    if (record.texels_per_metre !== task.texels) throw new Error(`textured at ${record.texels_per_metre} texels per metre, not ${task.texels}`);
    if (await page.locator("#texture-error").isVisible()) throw new Error(`error shown: ${await page.locator("#texture-error").textContent()}`);
    await shows(record.version, "image");
    const textureSeconds = (Date.now() - clicked) / 1000;
    const textureColours = await drawn("3-textured", task.samples);
    if ((await texturing("gpuTextures")) !== gpuBaseline + 1) throw new Error("textures on the GPU: not one more");
    const picture = await image("image", record);
    const texels = task.samples.map((p) => pixel(picture, texelOf(record, p)));
    const fromLabel = mean(textureColours.map((c, i) => Math.max(...c.map((x, k) => Math.abs(x - labelColours[i][k])))));
    const fit = correlation(textureColours.map(luminance), texels.map(luminance));
    const offTexel = mean(textureColours.map((c, i) => mean(c.map((x, k) => Math.abs(x - texels[i][k])))));
    console.log(`textured v${record.version} (${record.width} x ${record.height}) in ${textureSeconds.toFixed(2)} s (click to drawn): drawn ${fromLabel.toFixed(1)} from the label ` +
      `colour, ${offTexel.toFixed(1)} from the texels, correlation ${fit.toFixed(3)}`);
    if (fromLabel < 10) throw new Error("the polygon still shows its label colour");
    if (!(fit > 0.8) || offTexel > 12) throw new Error("the canvas does not show the texture where its texels lie");

    // the source mask: every sample shows the false colour of its texel's shot
    await page.locator("#surface-colouring").selectOption("mask");
    await shows(record.version, "mask");
    const mask = await image("mask", record);
    const maskColours = await drawn("4-mask", task.samples);
    const exact = mean(maskColours.map((c, i) => Number(same(c, pixel(mask, texelOf(record, task.samples[i])), 3))));
    console.log(`mask view: ${(100 * exact).toFixed(1)}% of the samples drawn in their texel's false colour`);
    if (exact < 0.9) throw new Error("the canvas does not show the source mask");
    // its key: the polygon's source shots in their colours
    await page.locator("#brush-sources li").first().waitFor();
    const key = await page.locator("#brush-sources li").evaluateAll((items) => items.map((li) => Number(li.dataset.shot)));
    if (!record.sources.every((shot) => key.includes(shot))) throw new Error(`the mask's key lists ${key}, not ${record.sources}`);

    // brush (B) a stroke from a chosen shot that sees it but is not the one the mask has there
    await page.keyboard.press("b");
    await page.waitForFunction((id) => window.__snapwrightTexture.brush().active &&
      window.__snapwrightTexture.brush().sources.length > 0 && window.__snapwrightTexture.brush().target === id, task.polygon);
    const { sources } = await server(`/api/textures/${task.polygon}/sources`);
    const colourOf = (shot) => {
      const hex = sources.find((source) => source.shot === shot).colour; // "#rrggbb"
      return [1, 3, 5].map((start) => parseInt(hex.slice(start, start + 2), 16));
    };
    const pick = (candidates, m, r, stroke, not = []) => candidates.find((shot) => sources.some((s) => s.shot === shot) &&
      !not.includes(shot) && strokeShare(m, r, stroke, colourOf(shot)) < 0.5);
    const chosen = pick(task.candidates, mask, record, task.stroke);
    if (chosen === undefined) throw new Error(`none of the shots ${task.candidates} is a source other than the mask's own there`);
    await page.locator(`#brush-sources input[value="${chosen}"]`).check();
    await page.locator("#brush-radius").fill(String(0.8 * task.radius));
    await page.keyboard.press("]"); // x 1.25
    const brush = await texturing("brush");
    if (brush.shot !== chosen || Math.abs(brush.radius - task.radius) > 1e-9) throw new Error(`brush state ${JSON.stringify(brush)}`);
    const before = { version: record.version, share: strokeShare(mask, record, task.stroke, colourOf(chosen)) };
    await drag(page, await screenOf(task.stroke), null, () => screenshot(page, "5-stroke"));
    const released = Date.now();
    const trail = changedPixels(...["4-mask", "5-stroke"].map((name) => PNG.sync.read(readFileSync(join(shots, `${name}.png`)))));
    if (trail < 300) throw new Error(`no trail of circles drawn while dragging (${trail} pixels changed)`);
    const painted = await expectServer("the brush stroke changed the texture", (m) => recordOf(m)?.version !== record.version);
    const brushed = recordOf(painted);
    await shows(brushed.version, "mask");
    const brushSeconds = (Date.now() - released) / 1000;
    const gpuBrushed = await texturing("gpuTextures");
    if (gpuBrushed !== gpuBaseline + 1) throw new Error(`the replaced mask stays on the GPU (${gpuBrushed} textures)`);
    const brushedMask = await image("mask", brushed);
    const share = strokeShare(brushedMask, brushed, task.stroke, colourOf(chosen));
    const brushedColours = await drawn("6-brushed", task.stroke);
    const drawnShare = mean(brushedColours.map((c) => Number(same(c, colourOf(chosen), 3))));
    console.log(`brushed from shot ${chosen} in ${brushSeconds.toFixed(2)} s (release to drawn; trail ${trail} px): ` +
      `v${record.version} -> v${brushed.version}, its colour under the stroke ` +
      `${(100 * before.share).toFixed(0)}% -> ${(100 * share).toFixed(0)}% (drawn ${(100 * drawnShare).toFixed(0)}%)`);
    if (share < 0.95) throw new Error("the mask under the stroke is not the chosen shot's");
    if (drawnShare < 0.8) throw new Error("the canvas does not show the brushed mask");
    const history = await server("/api/history");
    if (history.undo.at(-1)?.op !== "brush_texture") throw new Error(`last edit ${history.undo.at(-1)?.op}`);

    // undo: the version before the stroke, drawn again; redo: the stroke's
    await page.locator("#undo").click();
    const undone = recordOf(await expectServer("undo restored the texture", (m) => recordOf(m)?.version === before.version));
    await shows(undone.version, "mask");
    const undoneShare = mean((await drawn("7-undone", task.stroke)).map((c) => Number(same(c, colourOf(chosen), 3))));
    await page.locator("#redo").click();
    await expectServer("redo brushed again", (m) => recordOf(m)?.version === brushed.version);
    await shows(brushed.version, "mask");
    const redoneShare = mean((await drawn("8-redone", task.stroke)).map((c) => Number(same(c, colourOf(chosen), 3))));
    console.log(`undo: v${undone.version} (drawn ${(100 * undoneShare).toFixed(0)}% in shot ${chosen}'s colour); ` +
      `redo: v${brushed.version} (${(100 * redoneShare).toFixed(0)}%)`);
    if (Math.abs(undoneShare - before.share) > 0.25 || redoneShare < 0.8) throw new Error("undo / redo are not drawn");

    // the shot view: the brush paints with the shot looked at
    const viewed = pick(task.shot_candidates, brushedMask, brushed, task.shot_stroke, [chosen]);
    if (viewed === undefined) throw new Error(`none of the shots ${task.shot_candidates} suits the shot-view stroke`);
    await page.locator("#shot-picker").selectOption(String(viewed));
    await page.waitForFunction((id) => window.__snapwright.shot() === id &&
      getComputedStyle(document.querySelector(".shot-photo")).display === "block", viewed, { timeout: 15_000 });
    await idle();
    const inShot = await texturing("brush");
    if (!inShot.active || inShot.shot !== viewed) throw new Error(`in the shot view the brush paints with ${inShot.shot}, not ${viewed}`);
    await drag(page, await screenOf(task.shot_stroke), await page.context().newCDPSession(page));
    const shotPainted = recordOf(await expectServer("the shot-view stroke changed the texture",
      (m) => recordOf(m)?.version !== brushed.version));
    await screenshot(page, "9-shot-brushed");
    const pointer = (await texturing("brush")).pointer;
    if (pointer !== "touch") throw new Error(`the shot-view stroke came as ${pointer} events, not touch`);
    const shotShare = strokeShare(await image("mask", shotPainted), shotPainted, task.shot_stroke, colourOf(viewed));
    console.log(`shot view: brushed from shot ${viewed}, its colour under the stroke ${(100 * shotShare).toFixed(0)}%`);
    if (shotShare < 0.95) throw new Error("the shot-view stroke did not paint with the shot looked at");

    // back in 3D: "Texture all" at a resolution the server refuses shows its reason, then at one it takes
    await page.keyboard.press("b");
    await page.locator("#shot-leave").click();
    await page.waitForFunction(() => window.__snapwright.shot() === null);
    await page.locator("#texels-per-metre").fill("100000");
    await page.locator('#properties [data-action="texture-all"]').click();
    await page.locator("#texture-error").waitFor({ state: "visible" });
    const refusal = await page.locator("#texture-error").textContent();
    if (!/texels_per_metre/.test(refusal)) throw new Error(`the refusal does not name the input: ${refusal}`);
    console.log(`the panel shows: ${refusal}`);
    const edits = (await server("/api/history")).undo.length;
    await page.locator("#texels-per-metre").fill(String(task.texels / 4));
    await page.locator('#properties [data-action="texture-all"]').click();
    const all = await expectServer("every polygon a shot sees is textured",
      (m, h) => h.undo.length === edits + 1 && h.undo.at(-1).op === "texture_polygons");
    if (await page.locator("#texture-error").isVisible()) throw new Error("the earlier refusal is still shown");
    await page.locator("#surface-colouring").selectOption("texture");
    await page.waitForFunction(() => window.__snapwrightTexture.settled());
    await page.keyboard.press("f");
    await idle();
    await screenshot(page, "10-all-textured");
    const [shownAll, gpuAll] = [Object.keys(await texturing("shown")).length, await texturing("gpuTextures")];
    console.log(`texture all: ${all.textures.length} of ${all.polygons.length} polygons textured, ${shownAll} shown`);
    if (all.textures.length < all.polygons.length / 3 || shownAll !== all.textures.length || gpuAll !== gpuBaseline + shownAll) {
      throw new Error(`texture all: ${all.textures.length} records, ${shownAll} shown, ${gpuAll - gpuBaseline} on the GPU`);
    }

    // label colours: every texture leaves the GPU, the wall looks as before texturing
    await page.locator("#surface-colouring").selectOption("labels");
    await page.waitForFunction(() => window.__snapwrightTexture.settled());
    if ((await texturing("gpuTextures")) !== gpuBaseline) throw new Error("textures stay on the GPU in label colours");
    await page.locator('#properties [data-action="plane view"]').click();
    await page.waitForFunction(() => window.__snapwright.planeView() !== null);
    const again = await drawn("11-labels-again", task.samples);
    const back = mean(again.map((c, i) => Math.max(...c.map((x, k) => Math.abs(x - labelColours[i][k])))));
    if (back > 3) throw new Error(`label colours are not back (${back.toFixed(1)} off)`);

    if (problems.length) throw new Error(problems.join("\n"));
    console.log("e2e texture: all steps passed");
  } finally {
    await browser.close();
  }
}

/** Press at the stroke's first point (client coordinates), move through the rest, release: with the mouse, or with a
 * finger through the DevTools protocol's touch events (`touch`, a CDP session) when given; `pressed`
 * runs before the release. */
async function drag(page, points, touch, pressed) {
  const path = points.slice(1).flatMap((to, k) => [1, 2, 3, 4].map((step) => ({
    x: points[k].x + ((to.x - points[k].x) * step) / 4, y: points[k].y + ((to.y - points[k].y) * step) / 4 })));
  const finger = (type, at) => touch.send("Input.dispatchTouchEvent", { type, touchPoints: at ? [{ x: at.x, y: at.y }] : [] });
  if (touch) await finger("touchStart", points[0]);
  else {
    await page.mouse.move(points[0].x, points[0].y);
    await page.mouse.down();
  }
  for (const at of path) await (touch ? finger("touchMove", at) : page.mouse.move(at.x, at.y));
  const drawnPoints = (await page.evaluate(() => window.__snapwrightTexture.brush().stroke)).length;
  await pressed?.();
  await (touch ? finger("touchEnd") : page.mouse.up());
  if (drawnPoints < points.length) throw new Error(`the stroke's trail holds ${drawnPoints} points for ${points.length} given`);
}

main().catch((error) => {
  console.error(error);
  process.exit(1);
});
