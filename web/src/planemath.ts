// Between the pointer and a plane's 2D frame: p -> ((p - origin)·u, (p - origin)·v) and back.
import * as THREE from "three";
import type { Plane, Vec2, Vec3 } from "./api";
import type { Viewport } from "./scene";

/** The plane's (u, v) under the pointer, or null when the ray runs parallel to the plane. */
export function pointerOnPlane(viewport: Viewport, plane: Plane, clientX: number, clientY: number): Vec2 | null {
  const origin = viewport.toScene(plane.origin);
  const normal = new THREE.Vector3(...plane.normal);
  const hit = viewport.rayAt(clientX, clientY).ray.intersectPlane(
    new THREE.Plane().setFromNormalAndCoplanarPoint(normal, origin),
    new THREE.Vector3(),
  );
  if (!hit) return null;
  const relative = hit.sub(origin);
  return [relative.dot(new THREE.Vector3(...plane.u)), relative.dot(new THREE.Vector3(...plane.v))];
}

/** The world point of (u, v) on the plane. */
export function planePoint(plane: Plane, [u, v]: Vec2): Vec3 {
  return [0, 1, 2].map((axis) => plane.origin[axis] + u * plane.u[axis] + v * plane.v[axis]) as Vec3;
}

/** The world point's (u, v) on the plane (its projection). */
export function planeCoordinates(plane: Plane, point: Vec3): Vec2 {
  const relative = point.map((x, axis) => x - plane.origin[axis]);
  const dot = (axis: Vec3) => relative.reduce((sum, x, i) => sum + x * axis[i], 0);
  return [dot(plane.u), dot(plane.v)];
}

/** Whether (u, v) lies inside the ring (even-odd crossings). */
export function insideRing([u, v]: Vec2, ring: Vec2[]): boolean {
  let inside = false;
  for (let i = 0, j = ring.length - 1; i < ring.length; j = i++) {
    const [ui, vi] = ring[i];
    const [uj, vj] = ring[j];
    if (vi > v !== vj > v && u < ((uj - ui) * (v - vi)) / (vj - vi) + ui) inside = !inside;
  }
  return inside;
}
