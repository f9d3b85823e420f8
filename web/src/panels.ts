// The right-hand panels: the selected polygon's properties, the polygon hierarchy, the history.
import type { Polygon } from "./api";
import { h } from "./dom";
import type { PlaneView } from "./planeview";
import type { Store } from "./store";
import type { Tools } from "./tools";

const LABELS = ["", "ground", "wall", "roof", "window", "door", "balcony"]; // the server's LABELS, "" for none

/** What the properties panel's action buttons drive. */
export interface PanelActions {
  store: Store;
  tools: Tools;
  planeView: PlaneView;
}

/** `more`: controls shown under the properties for the selected polygons (the texture actions). */
export function mountPanels(actions: PanelActions, more?: (polygons: number[]) => HTMLElement): void {
  const { store } = actions;
  const properties = document.getElementById("properties")!;
  const outliner = document.getElementById("outliner")!;
  const history = document.getElementById("history")!;
  store.onModel(() => {
    properties.replaceChildren(h("h2", {}, "Properties"), propertiesOf(actions),
      ...(more ? [more(store.selectedPolygonIds())] : []));
    outliner.replaceChildren(h("h2", {}, "Polygons"), hierarchy(store));
    history.replaceChildren(h("h2", {}, "History"), historyList(store));
  });
}

function propertiesOf(actions: PanelActions): HTMLElement {
  const { store } = actions;
  const selection = store.model?.selection;
  if (selection?.kind === "plane") return planeProperties(actions, selection.id);
  if (selection?.kind === "segment") return segmentProperties(actions, selection.id);
  const polygon = store.selectedPolygon();
  if (!polygon) return h("p", { class: "muted" }, "Nothing selected. Click a polygon, Shift+click for its plane, or click cloud points for their segment.");
  const label = h(
    "select",
    { id: "label", "aria-label": "label", change: () => void store.apply({ op: "set_label", polygon: polygon.id, label: label.value }) },
    ...LABELS.map((name) => h("option", { value: name, selected: name === polygon.label },
      name || `(auto: ${store.model?.labels[polygon.id] || "none"})`)),
  );
  return h(
    "div",
    {},
    h(
      "dl",
      {},
      h("dt", {}, "polygon"), h("dd", { id: "prop-id" }, String(polygon.id)),
      h("dt", {}, "label"), h("dd", {}, label),
      h("dt", {}, "parent"), h("dd", { id: "prop-parent" }, polygon.parent === null ? "none" : String(polygon.parent)),
      h("dt", {}, "plane"), h("dd", {}, select(store, "plane", polygon.plane)),
      h("dt", {}, "segment"), h("dd", {}, polygon.segment >= 0 ? select(store, "segment", polygon.segment) : "none"),
      h("dt", {}, "vertices"), h("dd", {}, String(polygon.outer.length)),
      h("dt", {}, "holes"), h("dd", {}, String(polygon.holes.length)),
    ),
    buttons(
      ["plane view", "Plane view (P)", () => actions.planeView.enter()],
      ["sketch", "Sketch on this plane (K)", () => actions.tools.use("sketch")],
      ["hinge", "Hinge a new plane on an edge (H)", () => actions.tools.use("hinge")],
      ["flip", "Flip onto another plane (L)", () => actions.tools.use("flip")],
      ["transform", "Transform its component (T)", () => actions.tools.use("transform")],
      ["delete", "Delete (Del)", () => void store.apply({ op: "delete_polygon", polygon: polygon.id })],
    ),
  );
}

function planeProperties(actions: PanelActions, id: number): HTMLElement {
  const plane = actions.store.plane(id)!;
  const count = actions.store.model!.polygons.filter((p) => p.plane === id).length;
  return h(
    "div",
    {},
    h(
      "dl",
      {},
      h("dt", {}, "plane"), h("dd", { id: "prop-plane" }, String(id)),
      h("dt", {}, "normal"), h("dd", {}, plane.normal.map((x) => x.toFixed(3)).join(" ")),
      h("dt", {}, "offset"), h("dd", {}, `${plane.offset.toFixed(3)} m`),
      h("dt", {}, "segment"), h("dd", {}, plane.segment >= 0 ? select(actions.store, "segment", plane.segment) : "none"),
      h("dt", {}, "polygons"), h("dd", {}, String(count)),
    ),
    buttons(
      ["plane view", "Plane view (P)", () => actions.planeView.enter()],
      ["sketch", "Sketch a polygon on it (K)", () => actions.tools.use("sketch")],
    ),
  );
}

function segmentProperties(actions: PanelActions, id: number): HTMLElement {
  const { store } = actions;
  const segment = store.segment(id)!;
  const plane = store.segmentPlane(id);
  const count = store.model!.polygons.filter((p) => p.segment === id).length;
  return h(
    "div",
    {},
    h(
      "dl",
      {},
      h("dt", {}, "segment"), h("dd", { id: "prop-segment" }, String(id)),
      h("dt", {}, "points"), h("dd", {}, segment.points.toLocaleString()),
      h("dt", {}, "plane"), h("dd", {}, plane ? select(store, "plane", plane.id) : "none"),
      h("dt", {}, "polygons"), h("dd", {}, String(count)),
    ),
    buttons(
      ["plane view", "Plane view of its plane (P)", () => actions.planeView.enter()],
      ["sketch", "Sketch a polygon on its plane (K)", () => actions.tools.use("sketch")],
      ["split", "Split in two by k-means (parallel structures)", () => void store.apply({ op: "split_segment", segment: id })],
    ),
  );
}

/** A link that selects a plane or segment. */
function select(store: Store, kind: "plane" | "segment", id: number): HTMLElement {
  return h("button", { class: "link", "data-select": `${kind}-${id}`, title: `select ${kind} ${id}`,
    click: () => void store.apply({ op: "select", kind, id }) }, String(id));
}

function buttons(...entries: [string, string, () => void][]): HTMLElement {
  return h("div", { class: "actions" },
    ...entries.map(([action, text, run]) => h("button", { "data-action": action, click: run }, text)));
}

/** Polygons nested under their parents; side faces are folded into their polygon's count. */
function hierarchy(store: Store): HTMLElement {
  const polygons = store.model?.polygons ?? [];
  const children = new Map<number | null, Polygon[]>();
  for (const polygon of polygons) {
    if (polygon.side_of !== null) continue;
    const key = polygon.parent;
    children.set(key, [...(children.get(key) ?? []), polygon]);
  }
  const selected = store.selectedPolygon()?.id;
  const sides = (id: number) => polygons.filter((p) => p.side_of === id).length;
  const list = (parent: number | null): HTMLElement =>
    h(
      "ul",
      {},
      ...(children.get(parent) ?? []).map((polygon) => {
        const extra = sides(polygon.id) ? ` +${sides(polygon.id)} sides` : "";
        const item = h(
          "li",
          { class: polygon.id === selected ? "selected" : "", "data-polygon": String(polygon.id) },
          h("span", { click: () => void store.apply({ op: "select", kind: "polygon", id: polygon.id }) },
            `${polygon.id} ${polygon.label || store.model?.labels[polygon.id] || "(none)"}${extra}`),
        );
        if (children.has(polygon.id)) item.append(list(polygon.id));
        return item;
      }),
    );
  return list(null);
}

function historyList(store: Store): HTMLElement {
  const { undo, redo } = store.history;
  const items = [
    ...[...redo].reverse().map((entry) => h("li", { class: "redo" }, entry.op)),
    ...[...undo].reverse().map((entry, index) => h("li", { class: index === 0 ? "current" : "" }, entry.op)),
  ];
  return h("ul", { id: "history-list" }, ...(items.length ? items : [h("li", { class: "redo" }, "no edits yet")]));
}
