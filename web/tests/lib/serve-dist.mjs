// A static HTTP server on 127.0.0.1 (a free port) over web/dist, for pages that need no `snapwright serve`
// (the shadow benchmark pages): ES modules do not load from file:// URLs.
import { createServer } from "node:http";
import { readFile } from "node:fs/promises";
import { extname, join, normalize, resolve, sep } from "node:path";
import { fileURLToPath } from "node:url";

// WEB_DIST points at another build (e.g. `vite build --outDir /tmp/x` while web/dist is in use).
const DIST = resolve(process.env.WEB_DIST ?? fileURLToPath(new URL("../../dist", import.meta.url)));
const TYPES = { ".html": "text/html", ".js": "text/javascript", ".css": "text/css", ".json": "application/json",
  ".png": "image/png", ".glb": "model/gltf-binary", ".bin": "application/octet-stream", ".svg": "image/svg+xml" };

/** Serve `root` (default web/dist); resolves to { url, close }. Paths outside the root get 404. */
export async function serveDist(root = DIST) {
  const server = createServer(async (request, reply) => {
    const path = decodeURIComponent(new URL(request.url, "http://x").pathname);
    const file = normalize(join(root, path.endsWith("/") ? path + "index.html" : path));
    if (file !== root && !file.startsWith(root + sep)) { reply.writeHead(404).end(); return; }
    try {
      const body = await readFile(file);
      reply.writeHead(200, { "content-type": TYPES[extname(file)] ?? "application/octet-stream" }).end(body);
    } catch {
      reply.writeHead(404).end(`not found: ${path}`);
    }
  });
  await new Promise((done) => server.listen(0, "127.0.0.1", done));
  const { port } = server.address();
  return { url: `http://127.0.0.1:${port}`, close: () => new Promise((done) => server.close(done)) };
}
