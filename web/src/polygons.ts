// Polygons as three.js objects: a mesh triangulated in the plane's (u, v) frame plus outline loops.
import * as THREE from "three";
import type { Model, Polygon, Vec2, Vec3 } from "./api";

const LABEL_COLORS: Record<string, number> = {
  wall: 0xd9cbb0,
  roof: 0xb5523b,
  ground: 0x7f8c5a,
  window: 0x6fa8dc,
  door: 0x8e6b4a,
  balcony: 0xa9a9b3,
  "": 0xbfbfbf,
};
const SELECTED = new THREE.Color(0xff9d2e);
const HOVERED = new THREE.Color(0xffe0a8);
const OUTLINE = 0x20242a;
const OUTLINE_SELECTED = 0xff7a00;

interface PolygonObject {
  mesh: THREE.Mesh;
  outline: THREE.Group;
  base: THREE.Color;
}

/** All polygons of a model, positioned relative to `origin` so float32 keeps millimetres. */
export class PolygonLayer {
  readonly group = new THREE.Group();
  private objects = new Map<number, PolygonObject>();
  private selected: readonly number[] = [];
  private hovered: number | null = null;

  constructor(private readonly origin: THREE.Vector3) {}

  get meshes(): THREE.Mesh[] {
    return [...this.objects.values()].map((o) => o.mesh);
  }

  setModel(model: Model): void {
    this.dispose();
    for (const polygon of model.polygons) {
      const object = buildPolygon(polygon, model.labels[polygon.id] ?? polygon.label, this.origin);
      this.objects.set(polygon.id, object);
      this.group.add(object.mesh, object.outline);
    }
    this.highlight(this.selected, this.hovered);
  }

  /** Tint the selected polygons (one, or all on a selected plane) and the hovered one; everything
   * else keeps its label's colour. */
  highlight(selected: readonly number[], hovered: number | null): void {
    this.selected = selected;
    this.hovered = hovered;
    for (const [id, object] of this.objects) {
      const isSelected = selected.includes(id);
      const material = object.mesh.material as THREE.MeshLambertMaterial;
      const color = isSelected ? SELECTED : id === hovered ? HOVERED : null;
      material.color.copy(color ? object.base.clone().lerp(color, 0.7) : object.base);
      // the selected outline draws over everything, so it stays visible behind other faces
      object.outline.renderOrder = isSelected ? 2 : 0;
      for (const line of object.outline.children as THREE.LineLoop[]) {
        const lineMaterial = line.material as THREE.LineBasicMaterial;
        lineMaterial.color.setHex(isSelected ? OUTLINE_SELECTED : OUTLINE);
        lineMaterial.depthTest = !isSelected;
      }
    }
  }

  private dispose(): void {
    for (const object of this.objects.values()) {
      object.mesh.geometry.dispose();
      (object.mesh.material as THREE.Material).dispose();
      for (const line of object.outline.children as THREE.LineLoop[]) {
        line.geometry.dispose();
        (line.material as THREE.Material).dispose();
      }
    }
    this.group.clear();
    this.objects.clear();
  }
}

/** `label`: the polygon's own, or the one the server derives where none is set. */
function buildPolygon(polygon: Polygon, label: string, origin: THREE.Vector3): PolygonObject {
  const rings3d = [polygon.vertices3d, ...polygon.holes3d];
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute("position", new THREE.Float32BufferAttribute(flatten(rings3d.flat(), origin), 3));
  geometry.setIndex(triangulate(polygon.outer, polygon.holes));
  geometry.computeVertexNormals();
  const base = new THREE.Color(LABEL_COLORS[label] ?? LABEL_COLORS[""]);
  const material = new THREE.MeshLambertMaterial({
    color: base.clone(),
    side: THREE.DoubleSide,
    // outlines sit exactly on the faces; push the faces back so lines win the depth test
    polygonOffset: true,
    polygonOffsetFactor: 1,
    polygonOffsetUnits: 1,
  });
  const mesh = new THREE.Mesh(geometry, material);
  mesh.userData.polygonId = polygon.id;

  const outline = new THREE.Group();
  for (const ring of rings3d) {
    const line = new THREE.LineLoop(
      new THREE.BufferGeometry().setAttribute("position", new THREE.Float32BufferAttribute(flatten(ring, origin), 3)),
      new THREE.LineBasicMaterial({ color: OUTLINE }),
    );
    outline.add(line);
  }
  return { mesh, outline, base };
}

/** Triangle indices over the outer ring followed by the holes, found in the plane's 2D frame.
 * Earcut (behind ShapeUtils) handles either ring orientation, and DoubleSide shading makes
 * winding irrelevant, so the rings go in as the server sends them. */
function triangulate(outer: Vec2[], holes: Vec2[][]): number[] {
  const toVectors = (ring: Vec2[]) => ring.map(([u, v]) => new THREE.Vector2(u, v));
  return THREE.ShapeUtils.triangulateShape(toVectors(outer), holes.map(toVectors)).flat();
}

function flatten(points: Vec3[], origin: THREE.Vector3): number[] {
  return points.flatMap(([x, y, z]) => [x - origin.x, y - origin.y, z - origin.z]);
}
