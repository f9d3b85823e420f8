// The texturing controls (issue 11): "Texture" / "Texture all" at a chosen resolution under the
// selection's properties (busy while the server works, its refusal shown in place), the surface
// colouring among the view options (texture, source mask, label colours), and the brush: a toolbar
// button (B) and a panel with the radius and the polygon's sources in their mask colours.
import type { EditResult, Job, Operation, Shot, TextureSource } from "./api";
import { followJob } from "./jobs";
import { h } from "./dom";
import { MAX_RADIUS, MIN_RADIUS, type TextureBrush } from "./texturebrush";
import { SURFACE_COLOURINGS, type SurfaceColouring, type TextureLayer, textureRecord } from "./texturelayer";
import type { Store } from "./store";

const DEFAULT_TEXELS_PER_METRE = 200;
const COLOURING_NAMES: Record<SurfaceColouring, string> = {
  texture: "texture", mask: "source mask", labels: "label colours",
};

export interface Texturing {
  /** The properties panel's texture actions for the selected polygons (see panels.ts). */
  properties: (polygons: number[]) => HTMLElement;
  /** Show the controls for the project now open: only one with photos has them. */
  reload: () => Promise<void>;
}

/** Mount the toolbar controls, the brush panel and the texture actions, shown once the project turns
 * out to have photos. */
export function mountTexturing(store: Store, layer: TextureLayer, brush: TextureBrush, side: HTMLElement): Texturing {
  const toolbar = mountToolbarControls(store, layer, brush);
  // the brush panel's list of sources doubles as the mask view's key
  brush.legend = () => layer.colouring === "mask";
  layer.onChange(() => void brush.refreshSources());
  const panel = mountBrushPanel(store, layer, brush, side);
  const actions = new TextureActions(store);
  const reload = async () => {
    brush.stop();
    try {
      const { shots } = await store.api.shots();
      toolbar.forEach((control) => (control.hidden = !shots.length));
      actions.setAvailable(shots.length > 0);
      panel(shots);
    } catch (error) {
      store.status(`the shots did not load: ${(error as Error).message}`, "error");
    }
  };
  void reload();
  return { properties: (polygons) => actions.render(polygons), reload };
}

function mountToolbarControls(store: Store, layer: TextureLayer, brush: TextureBrush): HTMLElement[] {
  const toolbar = document.getElementById("toolbar")!;
  const button = h("button", { id: "brush", title: "Brush a textured polygon's texture from a shot (B)",
    click: () => brush.toggle() }, "Brush");
  const transform = toolbar.querySelector('[data-tool="transform"]');
  if (transform) transform.after(button);
  else toolbar.append(button);
  const colouring = h("select", { id: "surface-colouring", "aria-label": "surface colouring",
    title: "What textured polygons show: their texture, which shot each texel comes from, or their label colour",
    change: () => layer.setColouring(colouring.value as SurfaceColouring) },
  ...SURFACE_COLOURINGS.map((name) => h("option", { value: name }, `surfaces: ${COLOURING_NAMES[name]}`)));
  const cloudColouring = toolbar.querySelector('[aria-label="cloud colouring"]');
  if (cloudColouring) cloudColouring.before(colouring);
  else toolbar.append(colouring);
  const sync = () => {
    button.setAttribute("aria-pressed", String(brush.active));
    colouring.value = layer.colouring;
  };
  brush.onChange(sync);
  layer.onChange(sync);
  store.onModel(sync);
  sync();
  for (const control of [button, colouring]) control.hidden = true; // until the project's shots are known
  return [button, colouring];
}

/** The brush panel; the function returned names the shots once they are known. */
function mountBrushPanel(store: Store, layer: TextureLayer, brush: TextureBrush, side: HTMLElement):
  (shots: Shot[]) => void {
  let names = new Map<number, string>();
  const section = side.insertBefore(h("section", { id: "brush-panel", "aria-label": "Brush", hidden: true }),
    document.getElementById("outliner"));
  const radius = h("input", { id: "brush-radius", type: "range", min: String(MIN_RADIUS), max: String(MAX_RADIUS),
    step: "0.01", "aria-label": "brush radius", input: () => brush.setRadius(Number(radius.value)) });
  const radiusText = h("span", { id: "brush-radius-value" });
  const paints = h("p", { id: "brush-paints", class: "muted" });
  const list = h("ul", { id: "brush-sources" });
  const title = h("h2", {});
  const radiusControl = h("label", { class: "brush-radius" }, "radius ", radius, radiusText);
  section.append(title, radiusControl, paints, list);

  const source = ({ shot, colour, texels }: TextureSource, index: number, viewed: number | null) => {
    const radio = h("input", { type: "radio", name: "brush-shot", value: String(shot), checked: shot === brush.paintShot(),
      disabled: viewed !== null, hidden: !brush.active, change: () => brush.choose(shot) });
    return h("li", { "data-shot": String(shot) }, h("label", {}, radio,
      h("span", { class: "swatch", style: `background: ${colour}` }),
      ` ${shot} ${names.get(shot) ?? ""}${index === 0 ? " (best)" : ""}`,
      h("span", { class: "muted" }, ` ${texels.toLocaleString()} texel${texels === 1 ? "" : "s"}`)));
  };
  const render = () => {
    const legend = !brush.active && brush.legend() && brush.sources?.polygon === brush.target(); // the mask view's key
    section.hidden = !brush.active && !legend;
    if (section.hidden) return;
    title.textContent = brush.active ? "Brush" : "Source shots";
    radiusControl.hidden = !brush.active;
    if (legend) {
      paints.textContent = `the shots polygon ${brush.sources!.polygon}'s texels come from, in their mask colours`;
      paints.className = "muted";
      list.replaceChildren(...brush.sources!.shots.map((s, index) => source(s, index, null)));
      return;
    }
    radius.value = String(brush.radius);
    radiusText.textContent = ` ${brush.radius.toFixed(2)} m`;
    const target = brush.target();
    const viewed = brush.viewedShot();
    if (target === null) {
      paints.textContent = "select a textured polygon, then drag over it to repaint it from a shot";
      list.replaceChildren();
      return;
    }
    const sources = brush.sources?.polygon === target ? brush.sources.shots : [];
    const shot = brush.paintShot();
    const seen = sources.some((s) => s.shot === shot);
    paints.textContent = shot === null ? "choose the shot to paint with"
      : `paints polygon ${target} with shot ${shot}${viewed !== null ? " (the one shown)" : ""}` +
        (seen || !sources.length ? "" : ": that shot does not see this polygon");
    paints.className = shot !== null && sources.length && !seen ? "error" : "muted";
    list.replaceChildren(...sources.map((s, index) => source(s, index, viewed)));
  };
  brush.onChange(render);
  layer.onChange(render);
  store.onModel(render);
  render();
  return (shots) => {
    names = new Map(shots.map((shot) => [shot.id, shot.name]));
    render();
  };
}

/** The properties panel's texture actions; one element, kept across the panel's rebuilds. */
class TextureActions {
  private readonly texels = h("input", { id: "texels-per-metre", type: "number", min: "1", step: "10",
    value: String(DEFAULT_TEXELS_PER_METRE), "aria-label": "texels per metre" });
  private readonly textureButton = h("button", { "data-action": "texture",
    title: "Texture the selected polygons from the photos", click: () => void this.run(this.polygons) }, "Texture");
  private readonly allButton = h("button", { "data-action": "texture-all", title: "Texture every polygon from the photos",
    click: () => void this.run(null) }, "Texture all");
  private readonly info = h("p", { id: "texture-info", class: "muted" });
  private readonly busyText = h("span", {});
  // the server's job: its stage and fraction, streamed
  private readonly bar = h("progress", { id: "texture-progress", max: "1", value: "0" });
  private readonly busy = h("div", { id: "texture-busy", role: "status", hidden: true }, this.busyText, this.bar);
  private readonly error = h("div", { id: "texture-error", class: "error", role: "alert", hidden: true });
  private readonly element = h("div", { id: "texture-actions" },
    h("h2", {}, "Texture"),
    h("label", { class: "texels" }, "texels per metre ", this.texels),
    h("div", { class: "actions" }, this.textureButton, this.allButton),
    this.info, this.busy, this.error);
  private polygons: number[] = [];
  private running = false;
  private available = false;   // the project has photos

  constructor(private readonly store: Store) {}

  setAvailable(available: boolean): void {
    this.available = available;
    this.render(this.polygons);
  }

  render(polygons: number[]): HTMLElement {
    this.polygons = polygons;
    this.element.hidden = !this.available;
    const records = polygons.map((id) => textureRecord(this.store.model, id)).filter((r) => r !== undefined);
    this.textureButton.textContent = polygons.length > 1 ? `Texture ${polygons.length}` : "Texture";
    this.textureButton.disabled = this.running || !polygons.length;
    this.allButton.disabled = this.running || !this.store.model?.polygons.length;
    const one = records.length === 1 && polygons.length === 1 ? records[0] : null;
    this.info.textContent = one
      ? `textured: ${one.width} × ${one.height} texels (${one.texels_per_metre} per metre) from ${one.sources.length} shots`
      : polygons.length ? `${records.length} of ${polygons.length} textured` : "";
    return this.element;
  }

  /** Texture `polygons` (null: all of them) in one undoable edit. */
  private async run(polygons: number[] | null): Promise<void> {
    const texels = Number(this.texels.value);
    if (!(Number.isFinite(texels) && texels > 0)) {
      this.showError(`texels per metre must be a number above 0, not "${this.texels.value}"`);
      return;
    }
    const ids = polygons ?? this.store.model?.polygons.map((p) => p.id) ?? [];
    if (!ids.length || this.running) return;
    this.running = true;
    this.showError("");
    const began = performance.now();
    const what = `texturing ${plural(ids.length)} at ${texels} texels per metre`;
    let stage = "starting";
    const tick = () => {
      this.busyText.textContent = `${what}: ${stage}, ${((performance.now() - began) / 1000).toFixed(0)} s `;
    };
    this.bar.value = 0;
    tick();
    this.busy.hidden = false;
    const timer = window.setInterval(tick, 500);
    this.render(this.polygons);
    // left out, "polygons" means all of them; a job, so its progress shows while the server works
    const failure = await this.textureJob({ op: "texture_polygons", ...(polygons ? { polygons } : {}),
      texels_per_metre: texels }, (job) => {
      stage = job.stage || job.state;
      this.bar.value = job.fraction;
      tick();
    });
    window.clearInterval(timer);
    this.running = false;
    this.busy.hidden = true;
    const seconds = ((performance.now() - began) / 1000).toFixed(1);
    const done = ids.filter((id) => textureRecord(this.store.model, id)).length;
    if (failure !== null) {
      this.showError(failure);
      this.store.status(failure, "error");
    }
    else if (done < ids.length) {
      this.store.status(`textured ${done} of ${plural(ids.length)} in ${seconds} s: no shot sees the others`);
    }
    else this.store.status(`textured ${plural(ids.length)} in ${seconds} s`);
    this.render(this.polygons);
  }

  /** Run `operation` as a server job, then show the model it left; null, or why it failed. */
  private async textureJob(operation: Operation, update: (job: Job<EditResult>) => void): Promise<string | null> {
    let job: Job<EditResult>;
    try {
      job = await this.store.api.startOp(operation);
    } catch (error) {
      return error instanceof Error ? error.message : String(error);
    }
    const final = await followJob(this.store.api, job, update);
    if (final.state !== "done") return final.error ?? "texturing failed";
    await this.store.load();
    return null;
  }

  private showError(text: string): void {
    this.error.textContent = text;
    this.error.hidden = !text;
  }
}

function plural(count: number): string {
  return `${count} polygon${count === 1 ? "" : "s"}`;
}
