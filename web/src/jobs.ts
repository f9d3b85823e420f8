// "Open cloud…": upload a point cloud or name one under the server's data root, follow the
// reconstruction job's progress over its WebSocket, then open the new project in the editor.
import { type Api, ApiError, type Job } from "./api";
import { h } from "./dom";
import type { Store } from "./store";

const CLOUD_FILES = ".ply,.xyz,.pts,.txt,.las,.laz,.e57"; // the server's CLOUD_EXTENSIONS
const POLL_MS = 500; // when the progress socket is unavailable (e.g. a proxy without WebSockets)

/** What the dialog shows of the latest job, for the test hook. */
export interface JobView {
  id: number | null;
  state: Job["state"] | "idle" | "opened";
  stage: string;
  fraction: number;
  project: string | null;
  error: string | null;
}

export class OpenCloudDialog {
  readonly element: HTMLDialogElement;
  private readonly file: HTMLInputElement;
  private readonly path: HTMLInputElement;
  private readonly bar: HTMLProgressElement;
  private readonly stage: HTMLElement;
  private readonly message: HTMLElement;
  private readonly starts: HTMLButtonElement[];
  private view: JobView = { id: null, state: "idle", stage: "", fraction: 0, project: null, error: null };

  /** `open(name)` opens the finished project in the editor. */
  constructor(private readonly api: Api, private readonly store: Store,
              private readonly open: (name: string) => Promise<void>) {
    this.file = h("input", { type: "file", id: "cloud-file", accept: CLOUD_FILES, "aria-label": "point cloud file" });
    this.path = h("input", { type: "text", id: "cloud-path", placeholder: "e.g. scans/house.ply",
      "aria-label": "cloud path under the data root" });
    const upload = h("button", { id: "upload-cloud", type: "button", click: () => void this.startUpload() }, "Upload and reconstruct");
    const reconstruct = h("button", { id: "reconstruct-path", type: "button", click: () => void this.startPath() }, "Reconstruct");
    this.starts = [upload, reconstruct];
    this.bar = h("progress", { id: "job-progress", max: "1", value: "0" });
    this.stage = h("span", { id: "job-stage", class: "muted" }, "no job yet");
    this.message = h("p", { id: "job-message", class: "message" });
    this.path.addEventListener("keydown", (event) => { if (event.key === "Enter") void this.startPath(); });
    this.element = h(
      "dialog",
      { id: "open-cloud-dialog", "aria-label": "Open a point cloud" },
      h("h2", {}, "Open a point cloud"),
      h("p", { class: "muted" }, "The cloud is reconstructed into a new project, which then opens here."),
      h("fieldset", {}, h("legend", {}, "Upload a file"), this.file, upload),
      h("fieldset", {}, h("legend", {}, "Or a cloud under the server's data root"), this.path, reconstruct),
      h("div", { class: "job" }, this.bar, this.stage),
      this.message,
      h("div", { class: "actions" }, h("button", { type: "button", id: "close-open-cloud", click: () => this.element.close() }, "Close")),
    );
    document.body.append(this.element);
  }

  show(): void {
    if (!this.element.open) this.element.showModal();
  }

  state(): JobView {
    return { ...this.view };
  }

  private async startUpload(): Promise<void> {
    const file = this.file.files?.[0];
    if (!file) return this.fail("choose a cloud file first");
    await this.start(() => this.api.upload(file), file.name);
  }

  private async startPath(): Promise<void> {
    const path = this.path.value.trim();
    if (!path) return this.fail("give a cloud path relative to the server's data root");
    await this.start(() => this.api.reconstruct(path), path);
  }

  private async start(request: () => Promise<Job>, what: string): Promise<void> {
    this.busy(true);
    this.message.textContent = "";
    this.message.className = "message";
    this.show_({ id: null, state: "queued", stage: `sending ${what}`, fraction: 0, project: null, error: null });
    let job: Job;
    try {
      job = await request();
    } catch (error) {
      this.busy(false);
      const reason = error instanceof ApiError ? `the server refused (${error.status}): ${error.message}` : String(error);
      return this.fail(reason);
    }
    this.update(job);
    const finished = await this.follow(job);
    if (finished.state === "done" && finished.result) {
      try {
        this.show_({ ...this.view, stage: `opening ${finished.result.project}` });
        await this.open(finished.result.project);
        this.show_({ ...this.view, state: "opened", stage: `opened ${finished.result.project}`, project: finished.result.project });
        this.message.textContent = "";
      } catch (error) {
        this.fail(`the new project did not open: ${error instanceof Error ? error.message : String(error)}`);
      }
    } else {
      this.fail(`reconstruction failed: ${finished.error ?? "no reason given"}`);
    }
    this.busy(false);
  }

  private follow(job: Job): Promise<Job> {
    return followJob(this.api, job, (latest) => this.update(latest));
  }

  private update(job: Job): void {
    this.show_({ id: job.id, state: job.state, stage: job.stage || job.state, fraction: job.fraction,
      project: job.result?.project ?? null, error: job.error });
  }

  private show_(view: JobView): void {
    this.view = view;
    const fraction = Math.min(1, Math.max(0, view.fraction));
    this.bar.value = fraction;
    this.bar.setAttribute("aria-valuenow", String(Math.round(100 * fraction)));
    this.element.dataset.state = view.state;
    this.stage.textContent = `${Math.round(100 * fraction)}% ${view.stage}`;
  }

  private fail(reason: string): void {
    this.view = { ...this.view, state: this.view.id === null && this.view.state === "idle" ? "idle" : "failed", error: reason };
    this.element.dataset.state = this.view.state;
    this.message.textContent = reason;
    this.message.className = "message error";
    this.store.status(reason, "error");
  }

  private busy(on: boolean): void {
    this.starts.forEach((button) => (button.disabled = on));
  }
}

/** Resolves with the job's final snapshot, streamed over its WebSocket (polled if that fails);
 * `update` hears every state on the way. */
export function followJob<R>(api: Api, job: Job<R>, update: (job: Job<R>) => void): Promise<Job<R>> {
  if (job.state === "done" || job.state === "failed") return Promise.resolve(job);
  return new Promise((resolve) => {
    let last = job;
    let settled = false;
    const finish = (final: Job<R>) => { if (!settled) { settled = true; resolve(final); } };
    const poll = async () => {
      while (!settled) {
        try {
          last = await api.job<R>(job.id);
          update(last);
          if (last.state === "done" || last.state === "failed") return finish(last);
        } catch (error) {
          return finish({ ...last, state: "failed", error: `lost the job: ${String(error)}` });
        }
        await new Promise((wait) => setTimeout(wait, POLL_MS));
      }
    };
    let socket: WebSocket;
    try {
      socket = new WebSocket(api.progressUrl(job.id));
    } catch {
      void poll();
      return;
    }
    socket.addEventListener("message", (event) => {
      const message = JSON.parse(String(event.data)) as Partial<Job<R>>;
      if (message.state === undefined) {                      // {"error": "no job N"}
        finish({ ...last, state: "failed", error: message.error ?? "unknown job" });
        return;
      }
      last = { ...last, ...message } as Job<R>;
      update(last);
      if (last.state === "done" || last.state === "failed") finish(last);
    });
    // the socket closes after the last state; closing any earlier falls back to polling
    socket.addEventListener("close", () => { if (!settled) void poll(); });
  });
}
