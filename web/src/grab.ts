// What part of a polygon lies under the pointer, in screen space: a vertex, an edge, or neither.
import type { Polygon, Vec3 } from "./api";

export type Grab = { kind: "vertex"; ring: number; vertex: number } | { kind: "edge"; ring: number; edge: number };

const VERTEX_RADIUS = 12; // px around a vertex that still grabs it
const EDGE_RADIUS = 7;    // px either side of an edge

type Project = (point: Vec3) => { x: number; y: number };

/** Vertices win over edges, so a corner stays grabbable where its two edges meet. */
export function grabAt(polygon: Polygon, project: Project, x: number, y: number): Grab | null {
  const rings = [polygon.vertices3d, ...polygon.holes3d].map((ring) => ring.map(project));
  let best: Grab | null = null;
  let bestDistance = VERTEX_RADIUS;
  rings.forEach((ring, ringIndex) =>
    ring.forEach((screen, vertex) => {
      const distance = Math.hypot(screen.x - x, screen.y - y);
      if (distance < bestDistance) [best, bestDistance] = [{ kind: "vertex", ring: ringIndex, vertex }, distance];
    }),
  );
  if (best) return best;
  bestDistance = EDGE_RADIUS;
  rings.forEach((ring, ringIndex) =>
    ring.forEach((start, edge) => {
      const distance = segmentDistance(x, y, start, ring[(edge + 1) % ring.length]);
      if (distance < bestDistance) [best, bestDistance] = [{ kind: "edge", ring: ringIndex, edge }, distance];
    }),
  );
  return best;
}

function segmentDistance(x: number, y: number, a: { x: number; y: number }, b: { x: number; y: number }): number {
  const [dx, dy] = [b.x - a.x, b.y - a.y];
  const length2 = dx * dx + dy * dy;
  const t = length2 ? Math.max(0, Math.min(1, ((x - a.x) * dx + (y - a.y) * dy) / length2)) : 0;
  return Math.hypot(x - (a.x + t * dx), y - (a.y + t * dy));
}
