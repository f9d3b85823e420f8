// The benchmark's scenes (z up, metres): a box on a plane (the tests' analytic case) and a
// reconstructed building (bench/assets/house.glb, `snapwright synth l-shaped` → reconstruct →
// export) lit by lights whose size and distance give small, medium and large penumbrae.
import {
  Box3, BoxGeometry, Mesh, MeshStandardMaterial, PerspectiveCamera, PlaneGeometry, Scene, Vector3, type Object3D,
} from "three";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";
import { AreaLight } from "../render/arealight";

export type SceneName = "box" | "small" | "medium" | "large";

export interface BenchScene {
  scene: Scene;
  camera: PerspectiveCamera;
  light: AreaLight;
  /** What the shadow maps cover. */
  bounds: Box3;
  /** Axis-aligned boxes standing on the ground, for the CPU reference (box scene only). */
  boxes: Box3[];
}

const GREY = new MeshStandardMaterial({ color: 0xd8d2c8, roughness: 0.9 });
const GROUND = new MeshStandardMaterial({ color: 0x9aa39a, roughness: 1 });

function ground(size: number): Mesh {
  return new Mesh(new PlaneGeometry(size, size), GROUND);
}

function view(at: Vector3, target: Vector3, aspect: number): PerspectiveCamera {
  const camera = new PerspectiveCamera(45, aspect, 0.5, 400);
  camera.up.set(0, 0, 1);
  camera.position.copy(at);
  camera.lookAt(target);
  camera.updateMatrixWorld();
  return camera;
}

function light(size: number, at: Vector3, target: Vector3): AreaLight {
  const l = new AreaLight(size, size);
  l.position.copy(at);
  return l.lookAt(target);
}

function boxScene(aspect: number): BenchScene {
  const scene = new Scene();
  const box = new Box3(new Vector3(-1, -1, 0), new Vector3(1, 1, 2));
  const mesh = new Mesh(new BoxGeometry(2, 2, 2), GREY);
  mesh.position.set(0, 0, 1);
  scene.add(ground(60), mesh);
  return {
    scene, boxes: [box], bounds: new Box3(new Vector3(-8, -8, 0), new Vector3(8, 8, 2)),
    camera: view(new Vector3(-2, -9, 8), new Vector3(1.5, 1.5, 0), aspect),
    light: light(1.5, new Vector3(-4.5, -4, 7), new Vector3(0, 0, 0)),
  };
}

/** The reconstructed building, turned from glTF's y up to z up, standing at the origin. */
export async function loadHouse(glb: ArrayBuffer): Promise<Object3D> {
  const gltf = await new GLTFLoader().parseAsync(glb, "");
  const house = gltf.scene;
  house.rotation.x = Math.PI / 2;
  house.updateMatrixWorld(true);
  const box = new Box3().setFromObject(house);
  const centre = box.getCenter(new Vector3());
  house.position.set(-centre.x, -centre.y, -box.min.z);
  house.traverse((object) => { if ((object as Mesh).isMesh) (object as Mesh).material = GREY; });
  return house;
}

function houseScene(house: Object3D, aspect: number, name: Exclude<SceneName, "box">): BenchScene {
  const scene = new Scene();
  scene.add(ground(120), house.clone());
  const target = new Vector3(0, 0, 0);
  const around = (half: number) => new Box3(new Vector3(-half, -half, 0), new Vector3(half, half, 8));
  // small and medium: one view of the whole building, a light far away, 2 m and 2.5 m wide
  const far = new Vector3(-25, 20, 35);
  switch (name) {
    case "small":
      return { scene, bounds: around(22), boxes: [], light: light(2, far, target),
               camera: view(new Vector3(-14, -34, 22), new Vector3(2, 2, 2), aspect) };
    case "medium":
      return { scene, bounds: around(22), boxes: [], light: light(2.5, far, target),
               camera: view(new Vector3(-14, -34, 22), new Vector3(2, 2, 2), aspect) };
    case "large": // a wide light close by, the camera near the shadow behind the building
      return { scene, bounds: around(14), boxes: [], light: light(14, new Vector3(-6, 5, 18), target),
               camera: view(new Vector3(12, -14, 6), new Vector3(5, -7, 0), aspect) };
  }
}

export async function makeScene(name: SceneName, aspect: number, glb: ArrayBuffer | null): Promise<BenchScene> {
  if (name === "box") return boxScene(aspect);
  if (!glb) throw new Error(`scene ${name} needs the building (bench/assets/house.glb)`);
  return houseScene(await loadHouse(glb), aspect, name);
}
