// Picking: hover highlights the polygon under the pointer, a click selects it on the server.
// Clicking again on the same spot selects the next polygon behind (windows sit behind their wall).
import type { PointerHandler } from "./input";
import type { Viewport } from "./scene";
import type { Store } from "./store";

const SAME_SPOT = 4; // px

export class SelectionTool implements PointerHandler {
  hovered: number | null = null;
  private lastClick = { x: NaN, y: NaN };

  constructor(private readonly viewport: Viewport, private readonly store: Store, private readonly enabled: () => boolean) {
    store.onModel(() => this.refresh());
  }

  /** Re-tint after the model or the hover changed. */
  refresh(): void {
    this.viewport.polygons.highlight(this.store.selectedPolygon()?.id ?? null, this.hovered);
    this.viewport.requestRender();
  }

  hover(event: PointerEvent): void {
    const id = this.viewport.pick(event.clientX, event.clientY)[0] ?? null;
    if (id === this.hovered) return;
    this.hovered = id;
    this.refresh();
  }

  click(event: PointerEvent): boolean {
    if (!this.enabled()) return false;
    const hits = this.viewport.pick(event.clientX, event.clientY);
    const current = this.store.selectedPolygon()?.id;
    const again = Math.hypot(event.clientX - this.lastClick.x, event.clientY - this.lastClick.y) < SAME_SPOT;
    this.lastClick = { x: event.clientX, y: event.clientY };
    let next: number | undefined = hits[0];
    if (again && current !== undefined && hits.includes(current)) {
      next = hits[(hits.indexOf(current) + 1) % hits.length];
    }
    if (next === current) return true;
    void this.store.apply(next === undefined ? { op: "select", kind: "polygon" } : { op: "select", kind: "polygon", id: next });
    return true;
  }
}
