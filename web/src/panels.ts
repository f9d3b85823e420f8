// The right-hand panels: the selected polygon's properties, the polygon hierarchy, the history.
import type { Polygon } from "./api";
import { h } from "./dom";
import type { Store } from "./store";

const LABELS = ["", "ground", "wall", "roof", "window", "door", "balcony"]; // the server's LABELS, "" for none

export function mountPanels(store: Store): void {
  const properties = document.getElementById("properties")!;
  const outliner = document.getElementById("outliner")!;
  const history = document.getElementById("history")!;
  store.onModel(() => {
    properties.replaceChildren(h("h2", {}, "Properties"), propertiesOf(store));
    outliner.replaceChildren(h("h2", {}, "Polygons"), hierarchy(store));
    history.replaceChildren(h("h2", {}, "History"), historyList(store));
  });
}

function propertiesOf(store: Store): HTMLElement {
  const polygon = store.selectedPolygon();
  if (!polygon) return h("p", { class: "muted" }, "Nothing selected. Click a polygon.");
  const label = h(
    "select",
    { id: "label", "aria-label": "label", change: () => void store.apply({ op: "set_label", polygon: polygon.id, label: label.value }) },
    ...LABELS.map((name) => h("option", { value: name, selected: name === polygon.label }, name || "(none)")),
  );
  return h(
    "dl",
    {},
    h("dt", {}, "polygon"), h("dd", { id: "prop-id" }, String(polygon.id)),
    h("dt", {}, "label"), h("dd", {}, label),
    h("dt", {}, "parent"), h("dd", { id: "prop-parent" }, polygon.parent === null ? "none" : String(polygon.parent)),
    h("dt", {}, "plane"), h("dd", {}, String(polygon.plane)),
    h("dt", {}, "vertices"), h("dd", {}, String(polygon.outer.length)),
    h("dt", {}, "holes"), h("dd", {}, String(polygon.holes.length)),
  );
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
            `${polygon.id} ${polygon.label || "(none)"}${extra}`),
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
