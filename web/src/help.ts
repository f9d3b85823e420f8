// The help overlay (? or the Help button): every shortcut and gesture in one place.
import { h } from "./dom";

const ENTRIES: [string, string][] = [
  ["click", "select a polygon; click the same spot again for the one behind"],
  ["drag / one finger", "orbit (3D view)"],
  ["right-drag / two fingers", "pan"],
  ["wheel / pinch", "zoom"],
  ["O", "open a point cloud: upload one or name one under the data root; it is reconstructed and opened"],
  ["P", "plane view of the selected polygon's plane (again to leave)"],
  ["drag in plane view", "move the vertex, edge or whole polygon under the pointer"],
  ["right-click in plane view", "remove the vertex, or add one on the edge"],
  ["K", "sketch on the selected plane: click corners, double-click or Enter to finish"],
  ["C", "connect the selected polygon to the one clicked next (its parent)"],
  ["S / Escape", "back to selecting; Escape again leaves plane view"],
  ["Delete", "delete the selected polygon (and its side faces)"],
  ["F", "frame the whole model"],
  ["Ctrl+Z / Ctrl+Shift+Z", "undo / redo"],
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
