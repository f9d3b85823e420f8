// The editor's state: the server's model and the client's view of it. Every edit goes through
// the server; the store only keeps the latest answer and tells listeners.
import { Api, ApiError, History, Model, Operation, Plane, Polygon, Segment } from "./api";

type Listener = () => void;
export type StatusKind = "info" | "error";

export class Store {
  model: Model | null = null;
  history: History = { undo: [], redo: [] };
  private modelListeners: Listener[] = [];
  private statusListeners: ((text: string, kind: StatusKind) => void)[] = [];
  private busy = 0;
  private quietWaiters: (() => void)[] = [];

  constructor(readonly api: Api) {}

  onModel(listener: Listener): void { this.modelListeners.push(listener); }
  onStatus(listener: (text: string, kind: StatusKind) => void): void { this.statusListeners.push(listener); }

  status(text: string, kind: StatusKind = "info"): void {
    this.statusListeners.forEach((listener) => listener(text, kind));
  }

  async load(): Promise<void> {
    await this.replace(this.api.model());
  }

  /** Apply one edit; a refusal leaves the model as it was and shows the server's reason. */
  async apply(operation: Operation): Promise<boolean> {
    const ok = await this.replace(this.api.apply(operation));
    if (ok && operation.op !== "select") this.status(`${operation.op} done`);
    return ok;
  }

  async undo(): Promise<void> {
    if (await this.replace(this.api.undo())) this.status("undone");
  }

  async redo(): Promise<void> {
    if (await this.replace(this.api.redo())) this.status("redone");
  }

  /** Resolves once every edit sent so far has been answered and shown. */
  quiet(): Promise<void> {
    if (this.busy === 0) return this.api.quiet();
    return new Promise<void>((resolve) => this.quietWaiters.push(resolve)).then(() => this.api.quiet());
  }

  polygon(id: number | null | undefined): Polygon | undefined {
    return id == null ? undefined : this.model?.polygons.find((p) => p.id === id);
  }

  plane(id: number): Plane | undefined {
    return this.model?.planes.find((p) => p.id === id);
  }

  segment(id: number | null | undefined): Segment | undefined {
    return id == null ? undefined : this.model?.segments.find((s) => s.id === id);
  }

  /** A segment's own plane: of the planes fitted to it, the one closest to its current fit
   * (polygons may sit on planes of their own that came from the same segment). */
  segmentPlane(id: number): Plane | undefined {
    const segment = this.segment(id);
    if (!segment) return undefined;
    const distance = (plane: Plane) =>
      Math.abs(plane.offset - segment.offset) + 1 - plane.normal.reduce((sum, x, i) => sum + x * segment.normal[i], 0);
    const candidates = (this.model?.planes ?? []).filter((plane) => plane.segment === id);
    return candidates.sort((a, b) => distance(a) - distance(b))[0];
  }

  /** The plane the selection puts tools on: the selected plane, a polygon's plane or a segment's. */
  activePlane(): Plane | undefined {
    const selection = this.model?.selection;
    if (!selection) return undefined;
    if (selection.kind === "plane") return this.plane(selection.id);
    if (selection.kind === "polygon") {
      const polygon = this.polygon(selection.id);
      return polygon && this.plane(polygon.plane);
    }
    return this.segmentPlane(selection.id);
  }

  /** The polygons the selection stands for: the polygon, or all on the selected plane. */
  selectedPolygonIds(): number[] {
    const selection = this.model?.selection;
    if (selection?.kind === "polygon") return [selection.id];
    if (selection?.kind === "plane") return this.model!.polygons.filter((p) => p.plane === selection.id).map((p) => p.id);
    return [];
  }

  selectedSegment(): Segment | undefined {
    const selection = this.model?.selection;
    return selection?.kind === "segment" ? this.segment(selection.id) : undefined;
  }

  /** The selected polygon, if the selection is one. */
  selectedPolygon(): Polygon | undefined {
    const selection = this.model?.selection;
    return selection?.kind === "polygon" ? this.polygon(selection.id) : undefined;
  }

  private async replace(request: Promise<Model>): Promise<boolean> {
    this.busy++;
    try {
      const [model, history] = await Promise.all([request, request.then(() => this.api.history())]);
      this.model = model;
      this.history = history;
      this.modelListeners.forEach((listener) => listener());
      return true;
    } catch (error) {
      const text = error instanceof ApiError ? `refused: ${error.message}` : `failed: ${String(error)}`;
      this.status(text, "error");
      return false;
    } finally {
      this.busy--;
      if (this.busy === 0) this.quietWaiters.splice(0).forEach((resolve) => resolve());
    }
  }
}
