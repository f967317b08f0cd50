// The glue to the library's C ABI (src/wasm.rs): a JSON request is copied into the module's
// memory, `sn_call` runs it and returns the response's address and length in one u64.
// A trap (a panic: the target aborts; or a shader deep enough to exhaust the stack) leaves the
// instance unusable, so the next call starts a fresh one from the compiled module.
export class SdfNormals {
  static async load(url) {
    const module = await WebAssembly.compileStreaming(fetch(url));
    const s = new SdfNormals(module);
    await s.restart();
    return s;
  }
  constructor(module) { this.module = module; this.exports = null; }
  async restart() {
    const exports = (await WebAssembly.instantiate(this.module, {})).exports;
    if (typeof exports.sn_call !== 'function') throw new Error('not the sdf-normals module (no sn_call export)');
    this.exports = exports;
  }
  call(request) {
    if (!this.exports) throw new Error('the module is restarting');
    const e = this.exports;
    const bytes = new TextEncoder().encode(JSON.stringify(request));
    const p = e.sn_alloc(bytes.length);
    new Uint8Array(e.memory.buffer, p, bytes.length).set(bytes);
    let r;
    try {
      r = e.sn_call(p, bytes.length);
    } catch (err) {
      this.exports = null;
      this.restart();
      throw new Error(`the tool stopped inside the WebAssembly module (${err.message}); it has been restarted`);
    }
    e.sn_free(p, bytes.length);
    const at = Number(r >> 32n), len = Number(r & 0xffffffffn);
    const text = new TextDecoder().decode(new Uint8Array(e.memory.buffer, at, len));
    e.sn_free(at, len);
    return JSON.parse(text);
  }
}
