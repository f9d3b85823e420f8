// The help overlay (? or the Help button): every shortcut and gesture in one place.
import { h } from "./dom";

const ENTRIES: [string, string][] = [
  ["click", "select a polygon; click the same spot again for the one behind; on cloud points, their segment"],
  ["Shift+click", "select the plane of the polygon under the pointer (all its polygons)"],
  ["drag / one finger", "orbit (3D view)"],
  ["right-drag / two fingers", "pan"],
  ["wheel / pinch", "zoom"],
  ["O", "open a point cloud: upload one or name one under the data root; it is reconstructed and opened"],
  ["P", "plane view of the selected polygon's, plane's or segment's plane (again to leave)"],
  ["drag in plane view", "move the vertex, edge or whole polygon under the pointer; drop a polygon on another to merge them"],
  ["right-click in plane view", "remove the vertex, or add one on the edge"],
  ["K", "sketch on the selected plane (or segment's plane): click corners, double-click or Enter to finish"],
  ["C", "connect the selected polygon to the one clicked next (its parent)"],
  ["H", "hinge a new plane on an edge: click the edge, then (looking along it) one point of the plane"],
  ["L", "flip the selected polygon onto the plane of the polygon or segment clicked next"],
  ["T, then W / E", "transform the selected polygon's component: drag the gizmo to move (W) or rotate (E)"],
  ["S / Escape", "back to selecting; Escape again leaves plane view"],
  ["B", "brush the selected textured polygon: drag to repaint it from the shot picked in the Brush panel (in a shot: from its photo); B or Escape stops"],
  ["[ / ]", "brush radius smaller / larger"],
  ["Delete", "delete the selected polygon (and its side faces)"],
  ["F", "frame the whole model"],
  ["Ctrl+Z / Ctrl+Shift+Z", "undo / redo"],
  ["Photos panel", "fly to a shot (picker, ◀ ▶, neighbours); sketch on its photo: click corners, Enter snaps them to the photo's lines"],
  ["another shot while sketching", "the polygon's suggestions there: click one to pick it, X skips them (then sketch it by hand); three shots make it green"],
  ["drag a handle in a shot", "move the selected polygon's vertex on its plane; its edges snap to the photo's lines"],
  ["?", "this help"],
];

export class Help {
  private readonly overlay = h(
    "div",
    { id: "help", role: "dialog", "aria-label": "Help", hidden: true, click: () => this.toggle() },
    h("dl", {}, ...ENTRIES.flatMap(([keys, what]) => [h("dt", {}, keys), h("dd", {}, what)])),
  );

  constructor(container: HTMLElement) {
    container.append(this.overlay);
  }

  toggle(): void {
    this.overlay.hidden = !this.overlay.hidden;
  }
}
