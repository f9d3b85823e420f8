// Typed client for the `snapwright serve` HTTP API (see README "The server").

export type Vec2 = [number, number];
export type Vec3 = [number, number, number];

export interface Plane {
  id: number;
  normal: Vec3;
  offset: number;
  segment: number;
  origin: Vec3;
  u: Vec3;
  v: Vec3;
}

export interface Polygon {
  id: number;
  plane: number;
  outer: Vec2[];
  holes: Vec2[][];
  vertices3d: Vec3[];
  holes3d: Vec3[][];
  parent: number | null;
  label: string;
  segment: number;
  side_of: number | null;
}

/** A planar segment of the cloud: its fitted plane and how many points it holds. */
export interface Segment {
  id: number;
  normal: Vec3;
  offset: number;
  points: number;
}

export interface Selection {
  kind: "plane" | "polygon" | "segment";
  id: number;
}

/** A polygon's texture (issue 11): texel (i, j) of its PNG (column i, row j, row 0 first) has its
 * centre at origin + (i + 0.5) / t u + (j + 0.5) / t v, t = texels_per_metre. `version` names the
 * stored image: a new one for each texturing or brush stroke, the earlier one again after undo. */
export interface TextureRecord {
  polygon: number;
  version: number;
  origin: Vec3;
  u: Vec3;
  v: Vec3;
  texels_per_metre: number;
  width: number;
  height: number;
  /** The shots its texels come from. */
  sources: number[];
  /** After a brush stroke: texels under it that its shot does not see (they keep their source). */
  unreached?: number;
}

/** A shot that sees a polygon: its false colour in the source mask ("#rrggbb") and how many texels
 * it gives now. */
export interface TextureSource {
  shot: number;
  colour: string;
  texels: number;
}

export interface Model {
  planes: Plane[];
  polygons: Polygon[];
  segments: Segment[];
  /** The textured polygons' textures (absent from servers without texturing). */
  textures?: TextureRecord[];
  /** Every polygon's label by id: its own, or the one derived from its geometry and hierarchy. */
  labels: Record<string, string>;
  selection: Selection | null;
  closed: boolean;
  result?: unknown;
}

export interface HistoryEntry {
  seq: number;
  op: string;
  args: Record<string, unknown>;
}

export interface History {
  undo: HistoryEntry[];
  redo: HistoryEntry[];
}

export interface CloudInfo {
  points: number;
  offset?: Vec3;
  normals?: boolean;
  colors?: boolean;
  segments?: number;
}

export interface Settings {
  snapping: boolean;
}

/** A background job (reconstructing a cloud into a new project), as the server reports it. */
/** A background job (reconstruction, or a long edit); `result` by kind. */
export interface Job<R = ReconstructResult> {
  id: number;
  kind: string;
  state: "queued" | "running" | "done" | "failed";
  stage: string;
  fraction: number;
  started: number;
  finished: number | null;
  result: R | null;
  error: string | null;
}

export interface ReconstructResult { project: string; polygons: number; closed: boolean }
/** What an edit run as a job leaves: the record ids it changed, by kind. */
export interface EditResult { op: string; seq: number; changed: Record<string, number[]>; seconds: number }

/** One entry of the project's interaction log; `at` in unix seconds. */
export interface LogEntry {
  id: number;
  at: number;
  action: string;
  detail: Record<string, unknown>;
  seconds: number;
}

export interface Projects {
  current: string;
  projects: string[];
}

/** A photo of the project's network (undistorted pinhole pixels throughout). */
export interface Shot {
  id: number;
  name: string;
  width: number;
  height: number;
  center: Vec3;
  direction: Vec3;
  neighbours: number[];
  image: boolean;
}

/** A three.js camera matching a shot: matrices row-major, world coordinates. */
export interface ShotCamera {
  id: number;
  position: Vec3;
  matrix_world: number[][];
  projection: number[][];
  width: number;
  height: number;
  fov: number;
  aspect: number;
}

export interface SnapResult {
  corners: Vec2[];
  sketch: Vec2[];
  snapped: boolean[];
  support: number[];
}

export type GuidanceColour = "red" | "yellow" | "green";

/** A planar segment proposed for a sketch on a photo; `plane` is the model's plane of it, if any. */
export interface PlaneCandidate {
  segment: number;
  plane: number | null;
  h: number;
  m: number;
  n: number;
  r: number;
}

export interface PlaneCandidates {
  candidates: PlaneCandidate[];
  threshold: number;
  guidance: { colour: GuidanceColour; reason: string };
  /** How many shots the polygon is defined in (1 + the further views sent). */
  shots?: number;
  /** With further views: the DLT corners (world) and the largest reprojection residual. */
  triangulated?: { corners: Vec3[]; residual_px: number } | null;
}

/** The polygon placed in one shot (undistorted pixels, corners in the first view's order). */
export interface ShotPlacement {
  shot: number;
  points: Vec2[];
}

/** A placement of a polygon proposed in a further shot (thesis 6.5.2). */
export interface Suggestion {
  corners: Vec2[];
  score: number;
  colour: number;
  snapped: boolean[];
}

export interface Suggestions {
  suggestions: Suggestion[];
  /** The plain projection of the polygon's provisional corners (null: behind the shot). */
  projection: Vec2[] | null;
}

export type Operation = { op: string } & Record<string, unknown>;

export const EXPORT_FORMATS = ["obj", "ply", "glb", "gltf", "json", "ifc", "dxf"] as const;

/** A refusal from the server (4xx/5xx), carrying its "detail" message. */
export class ApiError extends Error {
  constructor(readonly status: number, message: string) {
    super(message);
  }
}

/** The client; it counts requests in flight so tests (and the UI) can wait for quiet. */
export class Api {
  private inFlight = 0;
  private quietWaiters: (() => void)[] = [];

  constructor(private readonly base = "") {}

  model(): Promise<Model> { return this.json("GET", "/api/model"); }
  apply(operation: Operation): Promise<Model> { return this.json("POST", "/api/ops", operation); }
  undo(): Promise<Model> { return this.json("POST", "/api/undo"); }
  redo(): Promise<Model> { return this.json("POST", "/api/redo"); }
  history(): Promise<History> { return this.json("GET", "/api/history"); }
  settings(): Promise<Settings> { return this.json("GET", "/api/settings"); }
  setSettings(settings: Settings): Promise<Settings> { return this.json("POST", "/api/settings", settings); }
  cloud(): Promise<CloudInfo> { return this.json("GET", "/api/cloud"); }

  shots(): Promise<{ shots: Shot[] }> { return this.json("GET", "/api/shots"); }
  shotCamera(id: number, near: number, far: number): Promise<ShotCamera> {
    return this.json("GET", `/api/shots/${id}/camera?near=${near}&far=${far}`);
  }
  shotImageUrl(id: number, maxSide: number): string { return `${this.base}/api/shots/${id}/image?max_side=${maxSide}`; }
  snapOnShot(id: number, points: Vec2[]): Promise<SnapResult> { return this.json("POST", `/api/shots/${id}/snap`, { points }); }
  /** Planes for a sketch on shot `id`: with further `views` (multi-shot), on an existing polygon's `plane` (6.4.3). */
  planesOnShot(id: number, points: Vec2[], views: ShotPlacement[] = [], plane: number | null = null): Promise<PlaneCandidates> {
    return this.json("POST", `/api/shots/${id}/planes`, { points, ...(views.length ? { views } : {}), ...(plane === null ? {} : { plane }) });
  }
  /** Suggestions for the polygon of `views` in shot `id`, on a known plane or segment's plane if given. */
  suggestOnShot(id: number, views: ShotPlacement[], on: { plane?: number; segment?: number } = {}): Promise<Suggestions> {
    return this.json("POST", `/api/shots/${id}/suggest`, { views, ...on });
  }
  /** The shot's LSD line segments, [x1, y1, x2, y2, width] in undistorted pixels. */
  shotSegments(id: number): Promise<{ segments: number[][] }> { return this.json("GET", `/api/shots/${id}/segments`); }

  /** A polygon's texture image (`kind` "image") or its source mask in false colour ("mask"), as PNG. */
  async textureImage(polygon: number, version: number, kind: "image" | "mask"): Promise<Blob> {
    const reply = await this.request("GET", `/api/textures/${polygon}/${kind}?version=${version}`);
    return reply.blob();
  }
  /** The shots that see a polygon, best first, with their mask colours. */
  textureSources(polygon: number): Promise<{ polygon: number; version: number; sources: TextureSource[] }> {
    return this.json("GET", `/api/textures/${polygon}/sources`);
  }

  log(after = 0): Promise<LogEntry[]> { return this.json("GET", `/api/log?after=${after}`); }
  projects(): Promise<Projects> { return this.json("GET", "/api/projects"); }
  openProject(name: string): Promise<Model> { return this.json("POST", "/api/projects/open", { name }); }
  job<R = ReconstructResult>(id: number): Promise<Job<R>> { return this.json("GET", `/api/jobs/${id}`); }
  /** An edit as a background job with progress (texturing); GET the model once it is done. */
  startOp(operation: Operation): Promise<Job<EditResult>> { return this.json("POST", "/api/jobs/ops", operation); }
  /** Reconstruct a cloud under the server's data root (a path relative to it). */
  reconstruct(path: string): Promise<Job> { return this.json("POST", "/api/jobs/reconstruct", { path }); }
  /** Upload a cloud file and reconstruct it. */
  upload(file: File): Promise<Job> {
    const form = new FormData();
    form.append("file", file, file.name);
    return this.json("POST", "/api/jobs/upload", form);
  }
  /** The WebSocket address streaming a job's progress. */
  progressUrl(id: number): string {
    const base = new URL(this.base || "/", window.location.href);
    base.protocol = base.protocol === "https:" ? "wss:" : "ws:";
    base.pathname = `${base.pathname.replace(/\/$/, "")}/api/jobs/${id}/progress`;
    return base.toString();
  }

  exportUrl(format: string): string { return `${this.base}/api/export?format=${encodeURIComponent(format)}`; }

  async cloudBuffer(name: "points" | "colors" | "labels", budget: number): Promise<ArrayBuffer> {
    const reply = await this.request("GET", `/api/cloud/${name}?budget=${budget}`);
    return reply.arrayBuffer();
  }

  /** Resolves once no request is in flight. */
  quiet(): Promise<void> {
    if (this.inFlight === 0) return Promise.resolve();
    return new Promise((resolve) => this.quietWaiters.push(resolve));
  }

  private async json<T>(method: string, path: string, body?: unknown): Promise<T> {
    const reply = await this.request(method, path, body);
    return (await reply.json()) as T;
  }

  private async request(method: string, path: string, body?: unknown): Promise<Response> {
    this.inFlight++;
    try {
      const form = body instanceof FormData; // the browser sets the multipart boundary itself
      const reply = await fetch(this.base + path, {
        method,
        headers: body === undefined || form ? undefined : { "Content-Type": "application/json" },
        body: body === undefined ? undefined : form ? body : JSON.stringify(body),
      });
      if (!reply.ok) throw new ApiError(reply.status, await detailOf(reply));
      return reply;
    } finally {
      this.inFlight--;
      if (this.inFlight === 0) this.quietWaiters.splice(0).forEach((resolve) => resolve());
    }
  }
}

async function detailOf(reply: Response): Promise<string> {
  try {
    const body = await reply.json();
    const detail = body?.detail;
    // FastAPI's validation errors give a list of {loc, msg}; edit errors give a string
    if (Array.isArray(detail)) return detail.map((d) => `${(d.loc ?? []).join(".")}: ${d.msg}`).join("; ");
    return String(detail ?? reply.statusText);
  } catch {
    return `${reply.status} ${reply.statusText}`;
  }
}
