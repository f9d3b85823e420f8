// The interaction timeline: the project's log (edits, undo/redo, settings, client notes), newest
// first, with time of day and duration. It fetches only the entries after the last one it has.
import type { Api, LogEntry } from "./api";
import { h } from "./dom";

const SHOWN = 300; // entries kept in the panel

export class Timeline {
  private entries: LogEntry[] = []; // oldest first
  private last = 0;
  private fetching: Promise<void> | null = null;
  private again = false;
  private readonly list: HTMLUListElement;

  constructor(private readonly api: Api, section: HTMLElement) {
    this.list = h("ul", { id: "timeline-list" });
    section.replaceChildren(h("h2", {}, "Timeline"), this.list);
    this.render();
  }

  /** Fetch what was logged since the last refresh; calls made while one runs fold into one more. */
  refresh(): Promise<void> {
    if (this.fetching) {
      this.again = true;
      return this.fetching;
    }
    this.fetching = (async () => {
      try {
        do {
          this.again = false;
          const fresh = (await this.api.log(this.last)).filter((entry) => entry.id > this.last);
          if (fresh.length) {
            this.entries = [...this.entries, ...fresh].slice(-SHOWN);
            this.last = fresh[fresh.length - 1].id;
            this.render();
          }
        } while (this.again);
      } catch (error) {
        console.warn(`the timeline did not refresh: ${String(error)}`);
      } finally {
        this.fetching = null;
      }
    })();
    return this.fetching;
  }

  /** Another project is open: its log starts over. */
  async reset(): Promise<void> {
    if (this.fetching) await this.fetching;
    this.entries = [];
    this.last = 0;
    this.render();
    await this.refresh();
  }

  private render(): void {
    const items = [...this.entries].reverse().map((entry) =>
      h("li", { "data-id": String(entry.id), "data-action": entry.action, title: JSON.stringify(entry.detail) },
        h("time", { datetime: new Date(entry.at * 1000).toISOString() }, timeOfDay(entry.at)),
        h("span", { class: "what" }, describe(entry)),
        h("span", { class: "took" }, duration(entry.seconds))));
    this.list.replaceChildren(...(items.length ? items : [h("li", { class: "redo" }, "nothing logged yet")]));
  }
}

function describe(entry: LogEntry): string {
  const op = entry.detail.op;
  return typeof op === "string" ? `${entry.action}: ${op}` : entry.action;
}

function timeOfDay(at: number): string {
  const time = new Date(at * 1000);
  return [time.getHours(), time.getMinutes(), time.getSeconds()].map((n) => String(n).padStart(2, "0")).join(":");
}

function duration(seconds: number): string {
  if (!seconds) return "";
  if (seconds < 1) return `${Math.round(seconds * 1000)} ms`;
  return seconds < 60 ? `${seconds.toFixed(1)} s` : `${Math.floor(seconds / 60)} min ${Math.round(seconds % 60)} s`;
}
