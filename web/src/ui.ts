// Toolbar, status bar and keyboard shortcuts.
import { EXPORT_FORMATS } from "./api";
import { type CloudColoring, POINT_BUDGETS } from "./cloud";
import { h } from "./dom";
import type { Help } from "./help";
import type { OpenCloudDialog } from "./jobs";
import type { PhotoSketch } from "./photosketch";
import type { PlaneView } from "./planeview";
import type { Viewport } from "./scene";
import type { ShotView } from "./shotview";
import type { Store } from "./store";
import type { Timeline } from "./timeline";
import type { ToolName, Tools } from "./tools";

export interface Editor {
  store: Store;
  viewport: Viewport;
  planeView: PlaneView;
  tools: Tools;
  help: Help;
  openCloud: OpenCloudDialog;
  timeline: Timeline;
  shotView: ShotView;
  photoSketch: PhotoSketch;
}

export function mountToolbar({ store, viewport, planeView, tools, help, openCloud }: Editor): void {
  const toolbar = document.getElementById("toolbar")!;
  const toolButton = (tool: ToolName, text: string, key: string) =>
    h("button", { "data-tool": tool, title: `${text} (${key})`, click: () => tools.use(tool) }, text);
  const planeButton = h("button", { id: "plane-view", title: "Plane view (P)", click: () => planeView.toggle() }, "Plane view");
  const snapping = h("input", { type: "checkbox", id: "snapping" });
  snapping.addEventListener("change", async () => {
    try {
      snapping.checked = (await store.api.setSettings({ snapping: snapping.checked })).snapping;
      store.status(`snapping ${snapping.checked ? "on" : "off"}`);
    } catch (error) {
      store.status(`refused: ${(error as Error).message}`, "error");
    }
  });
  void store.api.settings().then((settings) => (snapping.checked = settings.snapping));
  const coloring = h(
    "select",
    { "aria-label": "cloud colouring", change: () => {
      // hidden: the faces alone (points on a face show through it: its depth is offset behind them)
      viewport.cloud.points.visible = coloring.value !== "hidden";
      if (coloring.value !== "hidden") viewport.cloud.color(coloring.value as CloudColoring);
      viewport.requestRender();
    } },
    ...["segment", "rgb", "height", "hidden"].map((name) => h("option", { value: name }, `cloud: ${name}`)),
  );
  const budget = h(
    "select",
    { id: "point-budget", "aria-label": "point budget", title: "Point budget: the most cloud points loaded and drawn",
      change: () => {
        viewport.cloud.setBudget(Number(budget.value)).catch((error) =>
          store.status(`the cloud did not load: ${(error as Error).message}`, "error"));
      } },
    ...POINT_BUDGETS.map((count) => h("option", { value: String(count) }, `points: ${shortCount(count)}`)),
  );
  budget.value = String(viewport.cloud.budget);
  viewport.cloud.onChange(() => {
    const { total, loaded, drawn, loading } = viewport.cloud.state();
    budget.title = `Point budget: ${loaded.toLocaleString()} of ${total.toLocaleString()} points loaded` +
      `${loading ? " (loading more)" : ""}, ${drawn.toLocaleString()} drawn`;
  });
  const exportMenu = h(
    "div",
    { class: "menu" },
    h("button", { "aria-haspopup": "true" }, "Export ▾"),
    h("div", {}, ...EXPORT_FORMATS.map((format) => h("a", { href: store.api.exportUrl(format), download: "" }, format.toUpperCase()))),
  );
  toolbar.append(
    h("button", { id: "open-cloud", title: "Open a point cloud: reconstruct it into a new project (O)",
      click: () => openCloud.show() }, "Open cloud…"),
    h("span", { class: "sep" }),
    toolButton("select", "Select", "S"),
    toolButton("sketch", "Sketch", "K"),
    toolButton("connect", "Connect", "C"),
    toolButton("hinge", "Hinge plane", "H"),
    toolButton("flip", "Flip", "L"),
    toolButton("transform", "Transform", "T"),
    h("span", { class: "sep" }),
    planeButton,
    h("button", { title: "Frame all (F)", click: () => viewport.frameAll() }, "Frame"),
    h("span", { class: "sep" }),
    h("button", { id: "undo", title: "Undo (Ctrl+Z)", click: () => void store.undo() }, "Undo"),
    h("button", { id: "redo", title: "Redo (Ctrl+Shift+Z)", click: () => void store.redo() }, "Redo"),
    h("span", { class: "sep" }),
    h("label", {}, snapping, " snapping"),
    coloring,
    budget,
    exportMenu,
    h("button", { title: "Help (?)", click: () => help.toggle() }, "?"),
  );
  const sync = () => {
    toolbar.querySelectorAll<HTMLButtonElement>("[data-tool]").forEach((button) =>
      button.setAttribute("aria-pressed", String(button.dataset.tool === tools.tool)),
    );
    planeButton.setAttribute("aria-pressed", String(planeView.active));
    (toolbar.querySelector("#undo") as HTMLButtonElement).disabled = !store.history.undo.length;
    (toolbar.querySelector("#redo") as HTMLButtonElement).disabled = !store.history.redo.length;
  };
  tools.onChange(sync);
  planeView.onChange(sync);
  store.onModel(sync);
  sync();
}

function shortCount(count: number): string {
  return count >= 1_000_000 ? `${count / 1_000_000}M` : `${count / 1000}k`;
}

export function mountStatusBar(store: Store, planeView: PlaneView): void {
  const bar = document.getElementById("status")!;
  const closed = h("span", { id: "closed" });
  const count = h("span", { id: "count" });
  const mode = h("span", { id: "mode" });
  const message = h("span", { class: "message", id: "message" });
  bar.append(closed, count, mode, message);
  store.onModel(() => {
    const model = store.model!;
    closed.textContent = model.closed ? "closed" : "not closed";
    count.textContent = `${model.polygons.length} polygons`;
  });
  const showMode = () => (mode.textContent = planeView.active ? `plane view: plane ${planeView.plane!.id}` : "3D view");
  planeView.onChange(showMode);
  showMode();
  store.onStatus((text, kind) => {
    message.textContent = text;
    message.className = `message ${kind}`;
  });
}

export function bindKeys({ store, viewport, planeView, tools, help, openCloud }: Editor): void {
  window.addEventListener("keydown", (event) => {
    // typing into a field keeps its keys; a toggled checkbox keeping focus does not block shortcuts
    const target = event.target;
    if ((target instanceof HTMLInputElement && target.type !== "checkbox") || target instanceof HTMLSelectElement) return;
    if (openCloud.element.open) return; // a modal dialog keeps its keys
    const key = event.key.toLowerCase();
    if ((event.ctrlKey || event.metaKey) && key === "z") {
      event.preventDefault();
      void (event.shiftKey ? store.redo() : store.undo());
    } else if ((event.ctrlKey || event.metaKey) && key === "y") {
      event.preventDefault();
      void store.redo();
    } else if (event.ctrlKey || event.metaKey || event.altKey) {
      return;
    } else if (key === "?") {
      help.toggle();
    } else if (key === "o") {
      openCloud.show();
    } else if (key === "p") {
      planeView.toggle();
    } else if (key === "s") {
      tools.use("select");
    } else if (key === "k") {
      tools.use("sketch");
    } else if (tools.key(key)) {
      return;
    } else if (key === "c") {
      tools.use("connect");
    } else if (key === "h") {
      tools.use("hinge");
    } else if (key === "l") {
      tools.use("flip");
    } else if (key === "t") {
      tools.use("transform");
    } else if (key === "f") {
      viewport.frameAll();
    } else if (key === "delete" || key === "backspace") {
      const polygon = store.selectedPolygon();
      if (polygon) void store.apply({ op: "delete_polygon", polygon: polygon.id });
    } else if (key === "enter") {
      void tools.finishSketch();
    } else if (key === "escape") {
      if (tools.tool !== "select") tools.use("select");
      else planeView.exit();
    }
  });
}
