// The photos panel: the project's shots (picker, previous / next, neighbours: each a flight to the
// shot), the shot view's photo opacity, the LSD overlay, and the sketch-on-photo tool's controls:
// sketching on the photo or on the selected polygon's plane (6.4.3), the guidance bar (red / yellow /
// green with its reason), the shots the polygon is placed in, the suggestions of the shot shown
// (skip), the plane candidates to choose from, create and cancel.
// Made again for each project opened (a project without photos shows no panel).
import type { Shot } from "./api";
import { h } from "./dom";
import type { PhotoLines } from "./photolines";
import type { Editor } from "./ui";

export class PhotosPanel {
  private shots: Shot[] = [];
  private byId = new Map<number, Shot>();
  private section: HTMLElement | null = null;
  private render: () => void = () => undefined;

  constructor(private readonly editor: Editor, private readonly side: HTMLElement, private readonly lines: PhotoLines) {
    const { shotView, photoSketch, store } = editor;
    shotView.onChange(() => this.render());
    photoSketch.onChange(() => this.render());
    store.onModel(() => this.render()); // the selection offers its plane to sketch on
    window.addEventListener("keydown", (event) => {
      if (event.key === "Escape" && !event.defaultPrevented && shotView.active && !photoSketch.state.active) shotView.exit();
    });
  }

  /** Read the open project's shots and show the panel for them (none: no panel). */
  async reload(): Promise<void> {
    const { store, shotView, photoSketch } = this.editor;
    photoSketch.cancel();
    shotView.exit();
    this.lines.reset();
    this.section?.remove();
    this.section = null;
    this.render = () => undefined;
    this.shots = (await store.api.shots()).shots;
    this.byId = new Map(this.shots.map((shot) => [shot.id, shot]));
    if (this.shots.length) this.mount();
  }

  private open(shot: Shot | undefined): void {
    if (!shot) return;
    const { editor } = this;
    if (editor.planeView.active) editor.planeView.exit();
    editor.tools.use("select");
    editor.store.status(`shot ${shot.name}`);
    void editor.shotView.enter(shot);
  }

  private mount(): void {
    const { shotView } = this.editor;
    const { shots, byId } = this;
    const section = this.side.appendChild(h("section", { id: "photos", "aria-label": "Photos" }));
    this.section = section;
    const step = (by: number) => {
      const index = shots.findIndex((shot) => shot.id === shotView.shot?.id);
      this.open(shots[(index + by + shots.length) % shots.length]);
    };
    const picker = h("select", { id: "shot-picker", "aria-label": "shot", change: () => this.open(byId.get(Number(picker.value))) },
      h("option", { value: "" }, "3D view"),
      ...shots.map((shot) => h("option", { value: String(shot.id) }, `${shot.id} ${shot.name}${shot.image ? "" : " (no image)"}`)));
    const opacity = h("input", { id: "shot-opacity", type: "range", min: "0", max: "1", step: "0.05",
      value: String(shotView.opacity), "aria-label": "photo opacity",
      input: () => shotView.setOpacity(Number(opacity.value)) });
    const lines = h("input", { id: "shot-lines", type: "checkbox", checked: this.lines.shown,
      change: () => void this.lines.show(lines.checked) });
    const neighbours = h("div", { class: "actions", id: "shot-neighbours" });
    const sketchControls = h("div", { id: "photo-sketch-controls" });

    this.render = () => {
      const shot = shotView.shot;
      picker.value = shot ? String(shot.id) : "";
      neighbours.replaceChildren(...(shot?.neighbours ?? []).filter((id) => byId.has(id)).map((id) =>
        h("button", { "data-shot": String(id), title: byId.get(id)!.name, click: () => this.open(byId.get(id)) }, String(id))));
      sketchControls.replaceChildren(...(shot ? this.sketchPanel() : []));
    };
    section.append(
      h("h2", {}, "Photos"),
      h("div", { class: "actions" },
        h("button", { title: "Previous shot", click: () => step(-1) }, "◀"),
        picker,
        h("button", { title: "Next shot", click: () => step(1) }, "▶"),
        h("button", { id: "shot-leave", title: "Back to the 3D view (Escape)", click: () => shotView.exit() }, "3D")),
      h("label", { class: "shot-opacity" }, "photo ", opacity),
      h("label", { title: "Draw the photo's line segments (what sketches snap to)" }, lines, " line segments"),
      h("div", { class: "muted" }, "neighbours"),
      neighbours,
      sketchControls,
    );
    this.render();
  }

  private sketchPanel(): HTMLElement[] {
    const { photoSketch, store } = this.editor;
    const { active, corners, views, suggestions, suggesting, guidance, candidates, chosen, triangulated, plane } =
      photoSketch.state;
    if (!active) {
      const selected = store.selectedPolygon();
      return [h("div", { class: "actions" },
        h("button", { id: "photo-sketch", title: "Click corners on the photo", click: () => photoSketch.start() },
          "Sketch on photo"),
        ...(selected ? [h("button", { id: "photo-sketch-plane", title: "Sketch on the plane of the selected polygon",
          click: () => photoSketch.start(selected.plane) }, `Sketch on polygon ${selected.id}'s plane`)] : []))];
    }
    const out: HTMLElement[] = [];
    if (guidance) {
      out.push(h("div", { id: "guidance", class: `guidance ${guidance.colour}`, "data-colour": guidance.colour,
        role: "status" }, guidance.reason));
    }
    if (views.length) {
      out.push(h("p", { id: "photo-views", class: "muted", "data-shots": views.map((view) => view.shot).join(" ") },
        `placed in shot${views.length > 1 ? "s" : ""} ${views.map((view) => view.shot).join(", ")}` +
        (triangulated ? `; DLT residual ${triangulated.residual_px.toFixed(1)} px` : "")));
    }
    const here = photoSketch.here;
    if (suggesting) {
      out.push(h("p", { class: "muted" }, "looking for suggestions…"));
    } else if (suggestions.length) {
      out.push(h("p", { class: "muted" }, `${suggestions.length} suggestion(s): click one on the photo`),
        h("div", { class: "actions" },
          h("button", { id: "photo-skip", title: "Skip the suggestions of this shot (X)", click: () => photoSketch.skip() }, "Skip (X)")));
    } else if (!here) {
      const needed = views.length ? views[0].corners.length : 0;
      out.push(h("p", { class: "muted" }, `${corners.length}${needed ? ` of ${needed}` : ""} corners; Enter or double-click ends`),
        h("div", { class: "actions" }, h("button", { id: "photo-finish", click: () => void photoSketch.finish() }, "Snap (Enter)")));
    }
    if (plane !== null) out.push(h("p", { class: "muted" }, `on plane ${plane} (an existing polygon's)`));
    if (views.length === 1 && candidates.length && plane === null) {
      out.push(h("ul", { id: "plane-candidates" }, ...candidates.map((candidate, index) => {
        const radio = h("input", { type: "radio", name: "plane-candidate", value: String(index), checked: index === chosen,
          disabled: index > 0 && candidate.plane === null, change: () => photoSketch.choose(index) });
        return h("li", {}, h("label", {}, radio,
          ` segment ${candidate.segment}${candidate.plane === null ? "" : `, plane ${candidate.plane}`}: h = ${candidate.h.toFixed(2)}`));
      })));
    }
    const ready = views.length >= 2 || (views.length === 1 && (candidates.length > 0 || plane !== null));
    out.push(h("div", { class: "actions" },
      h("button", { id: "photo-create", disabled: !ready,
        title: views.length >= 2 ? "Triangulate the placements (DLT)" : "Lift onto the chosen plane",
        click: () => void photoSketch.create() }, "Create"),
      h("button", { id: "photo-cancel", click: () => photoSketch.cancel() }, "Cancel")));
    return out;
  }
}
