// Adaptive light-source sampling, level by level (thesis §3.3.3): the four corner maps always;
// then, for every quad of the current level, the banding test decides whether its four children
// and their new corner maps are needed, until no quad fails or the maximum depth is reached.
import { children, corners, descendants, grid3, MAX_DEPTH, ROOT, SampleTree, type Quad } from "./quadtree";
import type { Family } from "./comparison";

export interface SubdivisionResult {
  readonly tree: SampleTree;
  /** The deepest level that got maps (0: corners only). */
  readonly depth: number;
  /** Quads that went through the banding test. */
  readonly tested: number;
  /** Per tested level, each quad's count of texels that failed the banding test. */
  readonly failing: number[][];
}

export interface SubdivisionSteps {
  /** Render the maps of these new layers (their points are `tree.points[layer]`). */
  renderMaps(tree: SampleTree, layers: number[]): void;
  /** Failing texels per family and child quad. */
  countFailing(families: Family[]): number[][];
  /** Texels of the comparison target. */
  readonly texels: number;
}

interface Tested {
  readonly quads: Quad[];
  readonly family: Family;
}

/** `saturation`: when every quad of a level has more failing texels than this fraction of the
 * comparison target, all of them go to `maxDepth` untested (1 or more: never). */
export function subdivide(steps: SubdivisionSteps, maxDepth: number, allowedFailures: number, saturation: number): SubdivisionResult {
  const limit = Math.min(maxDepth, MAX_DEPTH);
  const tree = new SampleTree();
  steps.renderMaps(tree, tree.addLeaf(ROOT));
  let level: Tested[] = [{ quads: [ROOT], family: { layers: corners(ROOT).map((p) => tree.layerOf(p)) } }];
  let depth = 0;
  let tested = 0;
  const failingTexels: number[][] = [];
  while (depth < limit && level.length) {
    const counts = steps.countFailing(level.map((t) => t.family));
    tested += level.reduce((n, t) => n + t.quads.length, 0);
    const perQuad = counts.flat();
    failingTexels.push(perQuad);
    const quads = level.flatMap((t) => t.quads);
    const failing = quads.filter((_, q) => perQuad[q] > allowedFailures);
    if (!failing.length) break;
    if (failing.length === quads.length && perQuad.every((n) => n > saturation * steps.texels) && depth + 1 < limit) {
      // banding over a large part of the view under every quad: the levels below would end at the
      // maximum anyway, and testing them would cost more than fixed sampling (thesis §3.4.3)
      steps.renderMaps(tree, failing.flatMap((quad) => descendants(quad, limit).flatMap((leaf) => tree.addLeaf(leaf))));
      depth = limit;
      break;
    }
    const added = failing.flatMap((quad) => children(quad).flatMap((child) => tree.addLeaf(child)));
    steps.renderMaps(tree, added);
    depth++;
    level = failing.map((quad) => ({ quads: children(quad), family: { layers: grid3(quad).map((p) => tree.layerOf(p)) } }));
  }
  return { tree, depth, tested, failing: failingTexels };
}
