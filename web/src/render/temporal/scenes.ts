// The benchmark and test scenes (thesis 4.5 and Figs. 4.6-4.8), each a function of the frame number:
// where the objects, the camera and the light are. The three benchmark scenes share one city and one
// scripted camera path; they differ only in what casts shadows and what moves: nothing (static), a few
// vehicles among the buildings (mixed), or vehicles only (fully dynamic: every caster moves, as the
// paper's airplanes do).
import { BoxGeometry, Mesh, Object3D, PerspectiveCamera, PlaneGeometry, Scene, Vector3 } from "three";
import { PcssOptions } from "../pcss";
import { setMoving } from "./temporalpcss";

export const BENCH_SCENES = ["static", "mixed", "dynamic", "moving-light"] as const;
export const TEST_SCENES = ["trail", "inner-penumbra", "outer-penumbra"] as const;
export type SceneName = (typeof BENCH_SCENES)[number] | (typeof TEST_SCENES)[number];

export interface FrameScene {
  scene: Scene;
  camera: PerspectiveCamera;
  /** the area light: size and frustum (PcssOptions) and where it is at a frame */
  light: Omit<PcssOptions, "mapSize">;
  /** pose everything for `frame` (objects, camera, light) */
  update(frame: number, light: PerspectiveCamera): void;
}

function box(scene: Scene, size: [number, number, number], at: [number, number, number]): Mesh {
  const mesh = new Mesh(new BoxGeometry(...size));
  mesh.position.set(at[0], at[1] + size[1] / 2, at[2]);
  scene.add(mesh);
  return mesh;
}

function ground(scene: Scene, size: number): void {
  const plane = new Mesh(new PlaneGeometry(size, size));
  plane.rotation.x = -Math.PI / 2;
  scene.add(plane);
}

/** A small seeded generator (mulberry32), so every run builds the same city. */
function random(seed: number): () => number {
  return () => {
    seed = (seed + 0x6d2b79f5) | 0;
    let t = Math.imul(seed ^ (seed >>> 15), 1 | seed);
    t = (t + Math.imul(t ^ (t >>> 7), 61 | t)) ^ t;
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

interface City { scene: Scene; movers: { mesh: Mesh; pose: (frame: number) => Vector3 }[] }

/** What moves: nothing; a few cars and a drone among the buildings; or only vehicles (no buildings). */
type Traffic = "none" | "some" | "only";

/**
 * 4x4 blocks of buildings with poles at the crossings on a 70 m ground, and traffic: cars driving to
 * and fro along the streets, drones circling above the roofs.
 */
function city(traffic: Traffic): City {
  const scene = new Scene();
  const rand = random(7);
  ground(scene, 70);
  const lots = [-21, -7, 7, 21];
  lots.forEach((x) => lots.forEach((z) => {
    const size: [number, number, number] = [5 + 4 * rand(), 4 + 11 * rand(), 5 + 4 * rand()];
    const at: [number, number, number] = [x + 2 * (rand() - 0.5), 0, z + 2 * (rand() - 0.5)];
    if (traffic !== "only") box(scene, size, at);
  }));
  if (traffic !== "only") [-14, 0, 14].forEach((x) => [-14, 14].forEach((z) => box(scene, [0.5, 5, 0.5], [x + 1.5, 0, z + 1.5])));
  const streets = traffic === "only" ? [-14, 0, 14] : traffic === "some" ? [0, 14] : [];
  const movers: City["movers"] = [];
  streets.forEach((z, i) => {
    const car = box(scene, [3.2, 1.5, 1.7], [0, 0, 0]);
    movers.push({ mesh: car, pose: (f) => new Vector3(24 * Math.sin(0.02 * f + 2 * i), 0.75, z - 1.2) });
    if (traffic !== "only") return;
    const truck = box(scene, [2.2, 3, 6], [0, 0, 0]);   // and one along the crossing street
    movers.push({ mesh: truck, pose: (f) => new Vector3(z + 1.2, 1.5, 24 * Math.cos(0.017 * f + i)) });
  });
  const drones = traffic === "only" ? [0, Math.PI] : traffic === "some" ? [0] : [];
  drones.forEach((phase) => {
    const drone = box(scene, [2.5, 0.5, 2.5], [0, 0, 0]);
    movers.push({ mesh: drone, pose: (f) => new Vector3(15 * Math.cos(0.015 * f + phase), 19, 15 * Math.sin(0.015 * f + phase)) });
  });
  movers.forEach(({ mesh }) => setMoving(mesh, true));
  return { scene, movers };
}

const CITY_LIGHT = { lightRadius: 2.5, fov: 70, near: 35, far: 150 };
const CITY_LIGHT_POSITION = new Vector3(-30, 50, 22);

/** The scripted walkthrough: a slow orbit and dolly around the city centre. */
function cityCamera(camera: PerspectiveCamera, frame: number): void {
  const angle = 0.3 + 0.01 * frame;
  const radius = 52 - 8 * Math.sin(0.01 * frame);
  camera.position.set(radius * Math.cos(angle), 34 + 4 * Math.sin(0.013 * frame), radius * Math.sin(angle));
  camera.lookAt(0, 0, 0);
}

function aimLight(light: PerspectiveCamera, position: Vector3, target = new Vector3()): void {
  light.position.copy(position);
  light.lookAt(target);
}

function cityScene(name: (typeof BENCH_SCENES)[number], aspect: number): FrameScene {
  const { scene, movers } = city(name === "mixed" ? "some" : name === "dynamic" ? "only" : "none");
  const camera = new PerspectiveCamera(50, aspect, 1, 200);
  return {
    scene, camera, light: CITY_LIGHT,
    update(frame, light) {
      movers.forEach(({ mesh, pose }) => mesh.position.copy(pose(frame)));
      cityCamera(camera, frame);
      const position = name === "moving-light"
        ? CITY_LIGHT_POSITION.clone().applyAxisAngle(new Vector3(0, 1, 0), 0.004 * frame)
        : CITY_LIGHT_POSITION;
      aimLight(light, position);
    },
  };
}

/** A fixed camera and light over a small stage; `move` poses the one moving object. */
function stage(aspect: number, lightOptions: FrameScene["light"], eye: [number, number, number],
  look: [number, number, number], moving: Object3D, move: (frame: number) => void, scene: Scene): FrameScene {
  setMoving(moving, true);
  const camera = new PerspectiveCamera(50, aspect, 0.5, 200);
  camera.position.set(...eye);
  camera.lookAt(...look);
  return {
    scene, camera, light: lightOptions,
    update(frame, light) {
      move(frame);
      aimLight(light, new Vector3(0, 40, 0));
    },
  };
}

/** A box crossing the stage fast (3 m a frame): where its shadow was must be lit again at once. */
function trailScene(aspect: number): FrameScene {
  const scene = new Scene();
  ground(scene, 40);
  box(scene, [3, 6, 3], [-8, 0, 6]);
  const mover = box(scene, [2.5, 1, 2.5], [0, 0, 0]);
  return stage(aspect, { lightRadius: 4, fov: 60, near: 30, far: 80 }, [0, 30, 22], [0, 0, 0], mover,
    (f) => mover.position.set(-12 + ((3 * f) % 24), 4, 0), scene);
}

/**
 * Fig. 4.6: a platform rises and sinks under a static awning that hides it from the light centre, so
 * it lies in the awning's hard shadow; its part near the awning's edge is in the inner penumbra, whose
 * value changes with the platform's height. Only a movement map that sees through the awning (moving
 * objects drawn first) updates it; the platform's depth changes too little per frame for the depth test.
 */
function innerPenumbraScene(aspect: number): FrameScene {
  const scene = new Scene();
  ground(scene, 40);
  box(scene, [9, 0.3, 12], [-3.5, 12, 0]);                 // the awning, x from -8 to 1
  const platform = box(scene, [5, 0.4, 6], [0, 0, 0]);      // x from -4 to 1
  return stage(aspect, { lightRadius: 3, fov: 60, near: 24, far: 80 }, [8, 7, 7], [-1.5, 2.6, 0], platform,
    (f) => platform.position.set(-1.5, 2.6 + 0.8 * Math.sin(0.15 * f), 0), scene);
}

/**
 * Fig. 4.7: a drone high under the light casts a penumbra far wider than its hard shadow; a movement-map
 * lookup at the hard shadow's level misses the outer penumbra as it moves.
 */
function outerPenumbraScene(aspect: number): FrameScene {
  const scene = new Scene();
  ground(scene, 50);
  const drone = box(scene, [3, 0.5, 3], [0, 0, 0]);
  return stage(aspect, { lightRadius: 4, fov: 70, near: 10, far: 80 }, [0, 28, 20], [0, 0, 0], drone,
    (f) => drone.position.set(-8 + 0.4 * f, 22, 0), scene);
}

export function buildScene(name: SceneName, aspect: number): FrameScene {
  switch (name) {
    case "trail": return trailScene(aspect);
    case "inner-penumbra": return innerPenumbraScene(aspect);
    case "outer-penumbra": return outerPenumbraScene(aspect);
    default: return cityScene(name, aspect);
  }
}
