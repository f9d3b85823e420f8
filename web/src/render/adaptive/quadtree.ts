// The light's quadtree (thesis §3.3.3, Figure 3.5): sampling points live on a (2^D + 1)² lattice over
// the rectangle, D the maximum depth (4: 17 × 17 = 289 points). A quad at depth d covers 2^(D−d)
// lattice steps; subdividing it adds the points at its edge midpoints and centre. Pure bookkeeping,
// no GPU: the renderer asks which points are new and which layer holds each one.

export const MAX_DEPTH = 4;

export interface Quad {
  readonly depth: number;
  readonly i: number;
  readonly j: number;
}

/** A lattice point of the finest level; (a, b) ∈ [0, 2^MAX_DEPTH]². */
export interface LatticePoint {
  readonly a: number;
  readonly b: number;
}

export const ROOT: Quad = { depth: 0, i: 0, j: 0 };
const SIDE = 1 << MAX_DEPTH;

function step(quad: Quad): number {
  return SIDE >> quad.depth;
}

/** The 3 × 3 lattice points over a quad (row-major, b then a): its corners, edge midpoints and
 * centre. For a quad at MAX_DEPTH the midpoints would fall between lattice points; never asked. */
export function grid3(quad: Quad): LatticePoint[] {
  const s = step(quad);
  const points: LatticePoint[] = [];
  for (let y = 0; y < 3; y++) {
    for (let x = 0; x < 3; x++) points.push({ a: quad.i * s + (x * s) / 2, b: quad.j * s + (y * s) / 2 });
  }
  return points;
}

/** The four corners in the order (0,0), (1,0), (0,1), (1,1). */
export function corners(quad: Quad): LatticePoint[] {
  const s = step(quad);
  return [0, 1].flatMap((y) => [0, 1].map((x) => ({ a: (quad.i + x) * s, b: (quad.j + y) * s })));
}

/** The four sub-quads, in the corner order of `corners` (child c has grid3 index offset c%2, c>>1). */
export function children(quad: Quad): Quad[] {
  return [0, 1].flatMap((y) => [0, 1].map((x) => ({ depth: quad.depth + 1, i: 2 * quad.i + x, j: 2 * quad.j + y })));
}

/** The quads at `depth` inside `quad` (itself when it is that deep already). */
export function descendants(quad: Quad, depth: number): Quad[] {
  return quad.depth >= depth ? [quad] : children(quad).flatMap((child) => descendants(child, depth));
}

/** (u, v) ∈ [0, 1]² of a lattice point. */
export function uvOf(point: LatticePoint): [number, number] {
  return [point.a / SIDE, point.b / SIDE];
}

/** ω = 1 / (2^d + 1)² (thesis eq. 3.3), normalised so the weights sum to 1 whatever the depths. */
export function weights(depths: readonly number[]): number[] {
  const raw = depths.map((d) => 1 / ((1 << d) + 1) ** 2);
  const total = raw.reduce((sum, w) => sum + w, 0);
  return raw.map((w) => w / total);
}

/** The sampling points chosen so far, in creation order (which is also their map layer), each with
 * the depth of the finest leaf quad it is a corner of (its d in the weight formula). */
export class SampleTree {
  readonly points: LatticePoint[] = [];
  readonly depths: number[] = [];
  private readonly index = new Map<number, number>();

  /** Make `quad` a leaf: register its corners; returns the layers of the points that are new. */
  addLeaf(quad: Quad): number[] {
    const added: number[] = [];
    for (const point of corners(quad)) {
      const key = point.b * (SIDE + 1) + point.a;
      let layer = this.index.get(key);
      if (layer === undefined) {
        layer = this.points.length;
        this.index.set(key, layer);
        this.points.push(point);
        this.depths.push(quad.depth);
        added.push(layer);
      } else {
        this.depths[layer] = Math.max(this.depths[layer], quad.depth);
      }
    }
    return added;
  }

  /** The layer that holds a point; it must have been added. */
  layerOf(point: LatticePoint): number {
    const layer = this.index.get(point.b * (SIDE + 1) + point.a);
    if (layer === undefined) throw new Error(`lattice point (${point.a}, ${point.b}) has no shadow map`);
    return layer;
  }

  weights(): number[] {
    return weights(this.depths);
  }

  /** Every lattice point of `depth` as leaves: the uniform sampling (depth 4: the 289 ground truth). */
  static uniform(depth: number): SampleTree {
    const tree = new SampleTree();
    const n = 1 << depth;
    for (let j = 0; j < n; j++) for (let i = 0; i < n; i++) tree.addLeaf({ depth, i, j });
    return tree;
  }
}
