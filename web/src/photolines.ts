// The LSD overlay of the shot view: the shot's line segments (what sketches snap to, thesis 6.5.2)
// drawn over the photo when switched on; fetched once per shot.
import type { Api } from "./api";
import type { ShotView } from "./shotview";

const SVG = "http://www.w3.org/2000/svg";

export class PhotoLines {
  shown = false;
  private readonly layer: SVGGElement;
  private readonly segments = new Map<number, Promise<number[][]>>();

  constructor(private readonly view: ShotView, private readonly api: Api) {
    this.layer = view.layer("lines", 0);
    view.onChange(() => void this.draw());
  }

  async show(on: boolean): Promise<void> {
    this.shown = on;
    await this.draw();
  }

  /** Forget the fetched segments (another project is open). */
  reset(): void {
    this.segments.clear();
    this.layer.replaceChildren();
  }

  private async draw(): Promise<void> {
    const shot = this.view.shot;
    if (!this.shown || !shot) {
      this.layer.replaceChildren();
      return;
    }
    if (!this.segments.has(shot.id)) {
      const fetched = this.api.shotSegments(shot.id).then((reply) => reply.segments);
      fetched.catch(() => this.segments.delete(shot.id)); // a failed fetch is tried again next time
      this.segments.set(shot.id, fetched);
    }
    const lines = await this.segments.get(shot.id)!;
    if (!this.shown || this.view.shot !== shot) return;
    // one path for all segments: thousands of elements would slow the page down
    const element = document.createElementNS(SVG, "path");
    element.setAttribute("d", lines.map(([x1, y1, x2, y2]) => `M${x1} ${y1}L${x2} ${y2}`).join(""));
    element.setAttribute("class", "shot-lines");
    element.setAttribute("vector-effect", "non-scaling-stroke");
    element.dataset.count = String(lines.length);
    this.layer.replaceChildren(element);
  }
}
