// What graspmap's pages share (src/render/page.rs puts it before each page's script): the
// packed data and the vendored three.js read back from the page itself.

const $ = (id) => document.getElementById(id);

/** The bytes of a packed element: base64 of zlib-compressed data. */
async function unpack(id) {
  const text = atob($(id).textContent.trim());
  const raw = new Uint8Array(text.length);
  for (let i = 0; i < text.length; i++) raw[i] = text.charCodeAt(i);
  const stream = new Blob([raw]).stream().pipeThrough(new DecompressionStream('deflate'));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}

/** A blob URL of a packed JavaScript module, its imports renamed by `rename`. */
async function moduleUrl(id, rename) {
  const source = rename(new TextDecoder().decode(await unpack(id)));
  return URL.createObjectURL(new Blob([source], { type: 'text/javascript' }));
}

const TYPES = { u8: [Uint8Array, 1], i8: [Int8Array, 1], u32: [Uint32Array, 4], f32: [Float32Array, 4], f64: [Float64Array, 8] };

/** The array `name` of the data: its byte planes put back together. */
function array(bytes, meta, name) {
  const a = meta.arrays[name];
  const [Kind, size] = TYPES[a.type];
  const out = new Uint8Array(a.count * size);
  for (let b = 0; b < size; b++) {
    const plane = a.offset + b * a.count;
    for (let i = 0; i < a.count; i++) out[i * size + b] = bytes[plane + i];
  }
  return new Kind(out.buffer);
}

/** The page's data and three.js with its orbit controls, each module from a blob URL. */
async function loadPage() {
  const [bytes, coreUrl] = await Promise.all([unpack('data'), moduleUrl('three-core', (s) => s)]);
  const threeUrl = await moduleUrl('three-module', (s) => s.replaceAll("'./three.core.js'", JSON.stringify(coreUrl)));
  const orbitUrl = await moduleUrl('three-orbit', (s) => s.replace("from 'three'", `from ${JSON.stringify(threeUrl)}`));
  const THREE = await import(threeUrl);
  const { OrbitControls } = await import(orbitUrl);
  return { bytes, THREE, OrbitControls };
}
