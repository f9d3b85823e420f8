// The photos panel: the project's shots (picker, previous / next, neighbours), the shot view's
// photo opacity, and the sketch-on-photo tool's controls: the guidance bar (red / yellow / green
// with its reason), the plane candidates to choose from, create and cancel.
import type { Shot } from "./api";
import { h } from "./dom";
import type { Editor } from "./ui";

export async function mountShots(editor: Editor, side: HTMLElement): Promise<void> {
  const { store, shotView, photoSketch } = editor;
  const { shots } = await store.api.shots();
  if (!shots.length) return; // a project without photos shows no panel
  const byId = new Map(shots.map((shot) => [shot.id, shot]));
  const section = side.appendChild(h("section", { id: "photos", "aria-label": "Photos" }));

  const open = async (shot: Shot | undefined) => {
    if (!shot) return;
    if (editor.planeView.active) editor.planeView.exit();
    editor.tools.use("select");
    store.status(`shot ${shot.name}`);
    await shotView.enter(shot);
  };
  const step = (by: number) => {
    const index = shots.findIndex((shot) => shot.id === shotView.shot?.id);
    void open(shots[(index + by + shots.length) % shots.length]);
  };
  const picker = h("select", { id: "shot-picker", "aria-label": "shot", change: () => void open(byId.get(Number(picker.value))) },
    h("option", { value: "" }, "3D view"),
    ...shots.map((shot) => h("option", { value: String(shot.id) }, `${shot.id} ${shot.name}${shot.image ? "" : " (no image)"}`)));
  const opacity = h("input", { id: "shot-opacity", type: "range", min: "0", max: "1", step: "0.05",
    value: String(shotView.opacity), "aria-label": "photo opacity",
    input: () => shotView.setOpacity(Number(opacity.value)) });
  const neighbours = h("div", { class: "actions", id: "shot-neighbours" });
  const sketchControls = h("div", { id: "photo-sketch-controls" });

  const render = () => {
    const shot = shotView.shot;
    picker.value = shot ? String(shot.id) : "";
    neighbours.replaceChildren(...(shot?.neighbours ?? []).filter((id) => byId.has(id)).map((id) =>
      h("button", { "data-shot": String(id), title: byId.get(id)!.name, click: () => void open(byId.get(id)) }, String(id))));
    sketchControls.replaceChildren(...(shot ? sketchPanel(editor) : []));
  };
  section.append(
    h("h2", {}, "Photos"),
    h("div", { class: "actions" },
      h("button", { title: "Previous shot", click: () => step(-1) }, "◀"),
      picker,
      h("button", { title: "Next shot", click: () => step(1) }, "▶"),
      h("button", { id: "shot-leave", title: "Back to the 3D view (Escape)", click: () => shotView.exit() }, "3D")),
    h("label", { class: "shot-opacity" }, "photo ", opacity),
    h("div", { class: "muted" }, "neighbours"),
    neighbours,
    sketchControls,
  );
  shotView.onChange(render);
  photoSketch.onChange(render);
  window.addEventListener("keydown", (event) => {
    if (event.key === "Escape" && !event.defaultPrevented && shotView.active && !photoSketch.state.active) shotView.exit();
  });
  render();
}

function sketchPanel({ photoSketch }: Editor): HTMLElement[] {
  const { active, corners, snapped, guidance, candidates, chosen } = photoSketch.state;
  if (!active) {
    return [h("div", { class: "actions" }, h("button", { id: "photo-sketch", title: "Click corners on the photo",
      click: () => photoSketch.start() }, "Sketch on photo"))];
  }
  const out: HTMLElement[] = [];
  if (!snapped) {
    out.push(h("p", { class: "muted" }, `${corners.length} corners; Enter or double-click ends`),
      h("div", { class: "actions" },
        h("button", { id: "photo-finish", click: () => void photoSketch.finish() }, "Snap (Enter)"),
        h("button", { click: () => photoSketch.cancel() }, "Cancel")));
    return out;
  }
  if (guidance) {
    out.push(h("div", { id: "guidance", class: `guidance ${guidance.colour}`, "data-colour": guidance.colour,
      role: "status" }, guidance.reason));
  }
  out.push(h("ul", { id: "plane-candidates" }, ...candidates.map((candidate, index) => {
    const radio = h("input", { type: "radio", name: "plane-candidate", value: String(index), checked: index === chosen,
      disabled: index > 0 && candidate.plane === null, change: () => photoSketch.choose(index) });
    return h("li", {}, h("label", {}, radio,
      ` segment ${candidate.segment}${candidate.plane === null ? "" : `, plane ${candidate.plane}`}: h = ${candidate.h.toFixed(2)}`));
  })));
  out.push(h("div", { class: "actions" },
    h("button", { id: "photo-create", disabled: !candidates.length, click: () => void photoSketch.create() }, "Create"),
    h("button", { click: () => photoSketch.cancel() }, "Cancel")));
  return out;
}
