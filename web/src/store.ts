// The editor's state: the server's model and the client's view of it. Every edit goes through
// the server; the store only keeps the latest answer and tells listeners.
import { Api, ApiError, History, Model, Operation, Polygon } from "./api";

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

  plane(id: number) {
    return this.model?.planes.find((p) => p.id === id);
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
