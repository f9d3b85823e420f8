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
const WHITE = new THREE.Color(0xffffff);

/** A picture on a polygon's face (texturelayer.ts): the texture and the texture coordinates of a world point. */
export interface FaceTexture {
  map: THREE.Texture;
  uvOf(point: Vec3): Vec2;
}

interface PolygonObject {
  mesh: THREE.Mesh;
  outline: THREE.Group;
  base: THREE.Color;
  /** The label's colour, and the rings' corners in the order of the mesh's vertices (for texture coordinates). */
  label: THREE.Color;
  corners: Vec3[];
  textured: boolean;
}

/** All polygons of a model, positioned relative to `origin` so float32 keeps millimetres. */
export class PolygonLayer {
  readonly group = new THREE.Group();
  private objects = new Map<number, PolygonObject>();
  private selected: readonly number[] = [];
  private hovered: number | null = null;
  /** The picture each polygon shows instead of its label colour (set by texturelayer.ts); null: none. */
  textureOf: (polygon: number) => FaceTexture | null = () => null;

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
      const face = this.textureOf(polygon.id);
      if (face) dress(object, face);
    }
    this.highlight(this.selected, this.hovered);
  }

  /** Put on or take off the pictures `textureOf` names now (an image loaded, the colouring changed). */
  applyTextures(): void {
    for (const [id, object] of this.objects) dress(object, this.textureOf(id));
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
      // a picture keeps its colours (a mask's false colours must match their legend): its outline shows the selection
      const color = object.textured ? null : isSelected ? SELECTED : id === hovered ? HOVERED : null;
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
  return { mesh, outline, base, label: base, corners: rings3d.flat(), textured: false };
}

/** Show `face`'s picture on the polygon (unlit: a photo carries its own light, and false colours stay
 * exact), or its label colour again (lit, as built). */
function dress(object: PolygonObject, face: FaceTexture | null): void {
  const old = object.mesh.material as THREE.MeshLambertMaterial;
  if (face ? old.map === face.map : !object.textured) return; // as it is (one record per image)
  const shared = { side: old.side, polygonOffset: true, polygonOffsetFactor: old.polygonOffsetFactor,
    polygonOffsetUnits: old.polygonOffsetUnits };
  old.dispose();
  const geometry = object.mesh.geometry;
  if (face) {
    geometry.setAttribute("uv", new THREE.Float32BufferAttribute(object.corners.flatMap((p) => face.uvOf(p)), 2));
    object.mesh.material = new THREE.MeshBasicMaterial({ ...shared, map: face.map });
  } else {
    geometry.deleteAttribute("uv");
    object.mesh.material = new THREE.MeshLambertMaterial({ ...shared, color: object.label.clone() });
  }
  object.textured = face !== null;
  object.base = face ? WHITE : object.label;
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
