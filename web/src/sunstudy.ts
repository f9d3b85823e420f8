// The sun study: the model on a ground plane, lit by a sun-sized area light placed from a date,
// time and place, with physically based soft shadows (render/arealight.ts). Opt-in from its panel;
// while the camera moves only the four corner maps are drawn (with 2 × 2 PCF), and once it rests
// the adaptive subdivision renders the accurate shadow.
import * as THREE from "three";
import { AreaLight, AreaLightShadows } from "./render/arealight";
import { receiveAreaShadow } from "./render/adaptive/mask-material";
import { SUN_RADIUS_DEGREES, sunDirection, sunPosition } from "./render/sun";
import type { Viewport } from "./scene";

const GROUND = new THREE.MeshStandardMaterial({ color: 0xa7ab9f, roughness: 1 });

export class SunStudy {
  private shadows: AreaLightShadows | null = null;
  private readonly ground = new THREE.Mesh(new THREE.PlaneGeometry(1, 1), GROUND);
  private readonly patched = new WeakSet<THREE.Material>();
  private readonly sunLight: THREE.DirectionalLight | undefined;
  private readonly home = new THREE.Vector3();
  private readonly homeIntensity: number;
  when = new Date();
  latitude = 48.2;
  longitude = 16.37;

  constructor(private readonly viewport: Viewport) {
    this.sunLight = viewport.scene.children.find((o): o is THREE.DirectionalLight => (o as THREE.DirectionalLight).isDirectionalLight);
    this.home.copy(this.sunLight?.position ?? this.home);
    this.homeIntensity = this.sunLight?.intensity ?? 0;
  }

  get enabled(): boolean {
    return this.shadows !== null;
  }

  setEnabled(on: boolean): void {
    if (on === this.enabled) return;
    if (on) {
      this.shadows = new AreaLightShadows(this.viewport.renderer, new AreaLight(), { mapSize: 512 });
      this.shadows.casts = (o) => o === this.ground || this.viewport.polygons.meshes.includes(o as THREE.Mesh);
      this.viewport.scene.add(this.ground);
      this.viewport.beforeRender = (moving) => this.update(moving);
    } else {
      this.viewport.beforeRender = null;
      this.viewport.scene.remove(this.ground);
      this.shadows!.maskUniform.value = null; // patched materials read an empty mask: lit
      this.shadows!.dispose();
      this.shadows = null;
      this.sunLight?.position.copy(this.home);
      if (this.sunLight) this.sunLight.intensity = this.homeIntensity;
    }
    this.viewport.requestRender();
  }

  /** Place the sun and the ground, then render the shadow term for this frame. */
  private update(moving: boolean): void {
    const shadows = this.shadows!;
    const box = new THREE.Box3().setFromObject(this.viewport.polygons.group);
    if (box.isEmpty()) return;
    const size = box.getSize(new THREE.Vector3()).length();
    const centre = box.getCenter(new THREE.Vector3());
    const sun = sunPosition(this.when, this.latitude, this.longitude);
    const towards = sunDirection(sun);
    this.ground.scale.set(size * 6, size * 6, 1);
    this.ground.position.set(centre.x, centre.y, box.min.z - size * 1e-3);
    this.ground.updateMatrixWorld();
    this.sunLight?.position.copy(towards);
    if (this.sunLight) this.sunLight.intensity = sun.elevation > 0 ? this.homeIntensity : 0;
    // a square light as wide as the sun's disc, far enough for the model to see it as the sun does
    const distance = size * 8;
    shadows.light.width = shadows.light.height = 2 * distance * Math.tan((SUN_RADIUS_DEGREES * Math.PI) / 180);
    shadows.light.position.copy(centre).addScaledVector(towards, distance);
    shadows.light.lookAt(centre);
    // the maps cover the model and the ground its shadow can reach, shadows lengthening near the horizon
    const reach = Math.min(size * 3, box.getSize(new THREE.Vector3()).z / Math.tan(Math.max(sun.elevation, 5) * Math.PI / 180));
    shadows.bounds = box.clone().expandByVector(new THREE.Vector3(reach, reach, 0));
    this.patchMaterials();
    const buffer = this.viewport.renderer.getDrawingBufferSize(new THREE.Vector2());
    shadows.setSize(buffer.x, buffer.y);
    Object.assign(shadows.settings, moving ? { maxDepth: 0, pcf: 2 } : { maxDepth: 4, pcf: 1 });
    if (sun.elevation > 0) shadows.render(this.viewport.scene, this.viewport.camera);
  }

  private patchMaterials(): void {
    for (const mesh of [this.ground, ...this.viewport.polygons.meshes]) {
      for (const material of [mesh.material].flat()) {
        if (this.patched.has(material)) continue;
        receiveAreaShadow(material, this.shadows!.maskUniform);
        this.patched.add(material);
      }
    }
  }
}

/** The sun study's panel in the side bar: a toggle, date, time (UTC), latitude and longitude. */
export function mountSunStudy(viewport: Viewport, side: HTMLElement): SunStudy {
  const study = new SunStudy(viewport);
  const section = side.appendChild(Object.assign(document.createElement("section"), { id: "sunstudy" }));
  section.setAttribute("aria-label", "Sun study");
  section.innerHTML = `<h3>Sun study</h3>
    <label style="display:block"><input type="checkbox" name="on"> soft shadows of the sun</label>
    <label style="display:block">date <input type="date" name="date"></label>
    <label style="display:block">time (UTC) <input type="time" name="time"></label>
    <label style="display:block">latitude <input type="number" name="lat" step="0.01" min="-90" max="90"></label>
    <label style="display:block">longitude <input type="number" name="lon" step="0.01" min="-180" max="180"></label>`;
  const input = (name: string) => section.querySelector<HTMLInputElement>(`input[name=${name}]`)!;
  const iso = study.when.toISOString();
  input("date").value = iso.slice(0, 10);
  input("time").value = iso.slice(11, 16);
  input("lat").value = String(study.latitude);
  input("lon").value = String(study.longitude);
  section.addEventListener("change", () => {
    const when = new Date(`${input("date").value}T${input("time").value || "12:00"}:00Z`);
    if (!Number.isNaN(when.getTime())) study.when = when;
    study.latitude = Number(input("lat").value);
    study.longitude = Number(input("lon").value);
    study.setEnabled(input("on").checked);
    viewport.requestRender();
  });
  return study;
}
