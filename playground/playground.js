// The playground page: the editor (Image and Common tabs), check's findings on every input,
// fix's rewrite and diff, and the two passes rendered in WebGL2 as Shadertoy renders them.
// Check, fix and emit are the library in WebAssembly (sdf_normals.js); the WebGL2 fragment
// shader is the library's too (`webgl2`: the Shadertoy ES 3.00 header `verify --backend webgl2`
// compiles). `?selftest=1` drives the page from here and posts what it saw to `/done`
// (tests/tools/playground.rs).
import { SdfNormals } from './sdf_normals.js';

const $ = (id) => document.getElementById(id);
const editor = $('editor');
const state = {
  tab: 'image',
  text: { image: '', common: '' },
  // What the "original" render shows: the Image text as last typed (a Fix keeps it).
  original: '',
  fixed: null,
  t0: performance.now(),
  pausedAt: null,
  frame: 0,
  mouse: [0, 0, 0, 0],
};
let tool = null;

const escapeHtml = (s) => s.replace(/[&<>]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;' }[c]));

// UTF-16 offset of a 1-based line and column (columns count characters, as the tool's do).
function offsetOf(text, line, column) {
  const lines = text.split('\n');
  let at = 0;
  for (let i = 0; i < line - 1 && i < lines.length; i++) at += lines[i].length + 1;
  const here = Array.from(lines[line - 1] ?? '').slice(0, Math.max(0, column - 1)).join('');
  return at + here.length;
}

function request(op, extra = {}) {
  return { op, pass: state.text.image, common: state.text.common || null, ...extra };
}

function showHighlights(spans) {
  const text = editor.value;
  let html = '', at = 0;
  for (const s of spans.slice().sort((a, b) => a.start - b.start)) {
    if (s.start < at) continue;
    const end = Math.max(s.end, s.start + 1);
    html += escapeHtml(text.slice(at, s.start)) + `<mark class="${s.cls}">${escapeHtml(text.slice(s.start, end))}</mark>`;
    at = end;
  }
  $('backdrop').innerHTML = html + escapeHtml(text.slice(at)) + '\n';
  $('backdrop').scrollTop = editor.scrollTop;
  $('backdrop').scrollLeft = editor.scrollLeft;
}

// check's findings for both tabs, shown and highlighted (a parse error at its line).
function check() {
  const out = tool.call(request('check'));
  const inCommon = state.tab === 'common';
  const list = $('findings');
  list.innerHTML = '';
  const spans = [];
  for (const f of out.findings ?? []) {
    const li = document.createElement('li');
    li.dataset.code = f.code;
    li.className = f.severity;
    const where = f.in_common ? 'Common ' : '';
    li.innerHTML = `<span class="code">${f.code}</span> <span class="pos">${where}${f.line}:${f.column}</span> ${escapeHtml(f.message)}`
      + (f.help ? `<div class="help">help: ${escapeHtml(f.help)}</div>` : '')
      + (f.note ? `<div class="pos">note: ${escapeHtml(f.note)}</div>` : '')
      + (f.explain ? `<details><summary>explain ${f.code}</summary><pre class="explain">${escapeHtml(f.explain)}</pre></details>` : '');
    li.addEventListener('click', (ev) => {
      if (ev.target.closest('details')) return;
      if (f.in_common !== (state.tab === 'common')) switchTab(f.in_common ? 'common' : 'image');
      editor.focus();
      editor.setSelectionRange(f.start, f.end);
    });
    list.appendChild(li);
    if (f.in_common === inCommon) spans.push({ start: f.start, end: f.end, cls: f.severity });
  }
  const err = out.error;
  $('error').textContent = err ? (err.line ? `parse error at ${err.line}:${err.column}: ${err.message}` : `parse error: ${err.message}`) : '';
  if (err && err.line && !inCommon) {
    const at = offsetOf(editor.value, err.line, err.column);
    spans.push({ start: at, end: at + 1, cls: 'error' });
  }
  if (out.error === undefined && out.findings === undefined) $('error').textContent = JSON.stringify(out);
  showHighlights(spans);
  return out;
}

function fixPreview() {
  const out = tool.call(request('fix', { unsafe: $('unsafe').checked }));
  if (out.error) {
    state.fixed = null;
    $('diff').textContent = `no fix: ${out.error}`;
    return out;
  }
  state.fixed = out.text;
  showDiff(out.changed ? out.diff : '(nothing to fix)', out.skipped);
  return out;
}

function showDiff(diff, skipped = []) {
  $('diff').innerHTML = diff.split('\n').map((l) => {
    const cls = l.startsWith('+') && !l.startsWith('+++') ? 'add' : l.startsWith('-') && !l.startsWith('---') ? 'del' : '';
    return cls ? `<span class="${cls}">${escapeHtml(l)}</span>` : escapeHtml(l);
  }).join('\n') + skipped.map((s) => `\nskipped ${s.code} in ${s.function}: ${escapeHtml(s.reason)}`).join('');
}

// ---- WebGL2, as Shadertoy ----

class Renderer {
  constructor(canvas, errorEl) {
    this.canvas = canvas;
    this.errorEl = errorEl;
    this.gl = canvas.getContext('webgl2', { preserveDrawingBuffer: true, antialias: false });
    this.program = null;
  }
  compile(source) {
    const gl = this.gl;
    this.program = null;
    if (!gl) { this.errorEl.textContent = 'this browser has no WebGL2'; return false; }
    const shader = (type, text) => {
      const s = gl.createShader(type);
      gl.shaderSource(s, text);
      gl.compileShader(s);
      return s;
    };
    const vs = shader(gl.VERTEX_SHADER, source.vertex);
    const fs = shader(gl.FRAGMENT_SHADER, source.fragment);
    if (!gl.getShaderParameter(fs, gl.COMPILE_STATUS)) {
      this.errorEl.textContent = 'WebGL2 rejects the shader:\n' + userLog(gl.getShaderInfoLog(fs) ?? '', source);
      return false;
    }
    const p = gl.createProgram();
    gl.attachShader(p, vs);
    gl.attachShader(p, fs);
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) {
      this.errorEl.textContent = 'WebGL2 cannot link the shader:\n' + (gl.getProgramInfoLog(p) ?? '');
      return false;
    }
    this.errorEl.textContent = '';
    this.program = p;
    this.uniforms = source.uniforms.map((u) => ({ ...u, loc: gl.getUniformLocation(p, u.name) }));
    return true;
  }
  draw(t, frame, mouse) {
    const gl = this.gl;
    if (!this.program) { if (gl) { gl.clearColor(0, 0, 0, 1); gl.clear(gl.COLOR_BUFFER_BIT); } return; }
    const { width: w, height: h } = this.canvas;
    gl.viewport(0, 0, w, h);
    gl.useProgram(this.program);
    const d = new Date();
    const values = {
      iResolution: [w, h, 1], iTime: [t], iTimeDelta: [1 / 60], iFrameRate: [60], iFrame: [frame],
      iMouse: mouse, iChannelTime: [t, t, t, t], iChannelResolution: new Array(12).fill(0),
      iDate: [d.getFullYear(), d.getMonth(), d.getDate(), d.getHours() * 3600 + d.getMinutes() * 60 + d.getSeconds()],
      iSampleRate: [44100],
    };
    for (const u of this.uniforms) {
      if (u.loc !== null && values[u.name]) gl[`uniform${u.fn}v`](u.loc, values[u.name]);
    }
    gl.drawArrays(gl.TRIANGLES, 0, 3);
  }
  pixels() {
    const gl = this.gl, { width: w, height: h } = this.canvas;
    const px = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    return px;
  }
}

// WebGL2's `ERROR: 1:12:` is line 12 of the pass (`#line` numbers it source 1, Common 2).
function userLog(log, source) {
  return log.split('\n').filter((l) => l.trim()).map((l) => {
    for (const [n, name] of [[source.pass_source, 'Image'], [source.common_source, 'Common']]) {
      for (const level of ['ERROR', 'WARNING']) {
        const p = `${level}: ${n}:`;
        if (l.startsWith(p)) return `${level}: ${name}:${l.slice(p.length)}`;
      }
    }
    return l;
  }).join('\n');
}

const left = new Renderer($('left'), $('left-error'));
const right = new Renderer($('right'), $('right-error'));

function compileRenders() {
  const common = state.text.common || null;
  const src = (pass) => tool.call({ op: 'webgl2', pass, common });
  const okLeft = left.compile(src(state.original));
  const okRight = right.compile(src(state.fixed ?? state.original));
  return okLeft && okRight;
}

function now() { return state.pausedAt ?? (performance.now() - state.t0) / 1000; }

// Both passes at the same inputs, then their difference: pixels that differ and the largest
// channel difference.
function drawBoth(t) {
  left.draw(t, state.frame, state.mouse);
  right.draw(t, state.frame, state.mouse);
}

function difference() {
  if (!left.program || !right.program) { $('stats').textContent = 'no difference view: a pass did not compile'; return null; }
  const a = left.pixels(), b = right.pixels();
  const ctx = $('difference').getContext('2d');
  const img = ctx.createImageData($('difference').width, $('difference').height);
  let differing = 0, max = 0;
  const w = img.width, h = img.height;
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      // readPixels starts at the bottom row; the 2D canvas at the top.
      const i = (y * w + x) * 4, o = ((h - 1 - y) * w + x) * 4;
      let any = false;
      for (let c = 0; c < 3; c++) {
        const dd = Math.abs(a[i + c] - b[i + c]);
        if (dd) any = true;
        if (dd > max) max = dd;
        img.data[o + c] = Math.min(255, dd * 16);
      }
      img.data[o + 3] = 255;
      if (any) differing++;
    }
  }
  ctx.putImageData(img, 0, 0);
  $('stats').textContent = `${differing} of ${w * h} pixels differ; max channel difference ${max}/255 (at iTime ${now().toFixed(2)})`;
  return { differing, max, pixels: w * h, distinct: distinctColours(a), distinct_fixed: distinctColours(b) };
}

function distinctColours(px) {
  const seen = new Set();
  for (let i = 0; i < px.length && seen.size < 64; i += 4 * 97) seen.add((px[i] << 16) | (px[i + 1] << 8) | px[i + 2]);
  return seen.size;
}

let lastDiff = 0;
function loop() {
  drawBoth(now());
  state.frame++;
  if (performance.now() - lastDiff > 500) { lastDiff = performance.now(); difference(); }
  requestAnimationFrame(loop);
}

// iMouse as Shadertoy: xy while the button is down, zw the click (negative once released).
for (const c of [$('left'), $('right')]) {
  const at = (e) => { const r = c.getBoundingClientRect(); return [e.clientX - r.left, c.height - (e.clientY - r.top)]; };
  c.addEventListener('mousedown', (e) => { const [x, y] = at(e); state.mouse = [x, y, x, y]; });
  c.addEventListener('mousemove', (e) => { if (e.buttons) { const [x, y] = at(e); state.mouse[0] = x; state.mouse[1] = y; } });
  c.addEventListener('mouseup', () => { state.mouse[2] = -Math.abs(state.mouse[2]); state.mouse[3] = -Math.abs(state.mouse[3]); });
}

// ---- editing ----

let pending = null;
function changed() {
  state.text[state.tab] = editor.value;
  if (state.tab === 'image') state.original = editor.value;
  try {
    check();
  } catch (e) {
    $('error').textContent = e.message;
    return;
  }
  // The fix and the renders cost more than a keystroke should: once typing pauses.
  clearTimeout(pending);
  pending = setTimeout(refresh, 250);
}

function refresh() {
  clearTimeout(pending);
  try {
    fixPreview();
    compileRenders();
  } catch (e) {
    $('error').textContent = e.message;
  }
}

function switchTab(tab) {
  state.text[state.tab] = editor.value;
  state.tab = tab;
  editor.value = state.text[tab];
  $('tab-image').classList.toggle('on', tab === 'image');
  $('tab-common').classList.toggle('on', tab === 'common');
  check();
}

// The fix goes into the editor; the original render keeps the text before it.
function applyFix() {
  if (state.tab !== 'image') switchTab('image');
  const out = fixPreview();
  if (out.error || !out.changed) return out;
  editor.value = out.text;
  state.text.image = out.text;
  check();
  compileRenders();
  return out;
}

editor.addEventListener('input', changed);
editor.addEventListener('scroll', () => { $('backdrop').scrollTop = editor.scrollTop; $('backdrop').scrollLeft = editor.scrollLeft; });
$('tab-image').addEventListener('click', () => switchTab('image'));
$('tab-common').addEventListener('click', () => switchTab('common'));
$('fix').addEventListener('click', applyFix);
$('unsafe').addEventListener('change', refresh);
$('pause').addEventListener('change', () => { state.pausedAt = $('pause').checked ? now() : null; if (!$('pause').checked) state.t0 = performance.now() - 0; });
$('emit').addEventListener('click', () => {
  const out = tool.call(request('emit'));
  $('wgsl').textContent = out.wgsl ?? (out.errors ?? []).map((e) => `${e.line}:${e.column}: ${e.message}`).join('\n');
});

// ---- the self-test (?selftest=1) ----

const frame = () => new Promise((r) => requestAnimationFrame(() => r()));

function type(text) {
  editor.value = text;
  editor.dispatchEvent(new Event('input'));
}

async function selftest(fixture) {
  const r = { renderer: '' };
  const gl = left.gl;
  const dbg = gl && gl.getExtension('WEBGL_debug_renderer_info');
  r.renderer = gl ? gl.getParameter(dbg ? dbg.UNMASKED_RENDERER_WEBGL : gl.RENDERER) : 'no WebGL2';
  state.pausedAt = 1.7;
  // A keystroke to findings on screen: the input event's handler (check in WebAssembly, the
  // list and the highlights) up to the next frame, over 20 keystrokes; the median.
  // The handler alone is the tool's share; the frame after it also waits for the two renders
  // the animation draws (on SwiftShader, the CPU).
  const times = [], handler = [];
  for (let i = 0; i < 20; i++) {
    const t = performance.now();
    type(fixture + ' '.repeat(i % 2));
    handler.push(performance.now() - t);
    await frame();
    times.push(performance.now() - t);
  }
  const median = (v) => v.slice().sort((a, b) => a - b)[10];
  r.keystroke_to_findings_ms = { median: median(times), max: Math.max(...times), handler_median: median(handler) };
  type(fixture);
  r.findings = [...document.querySelectorAll('#findings li')].map((li) => li.dataset.code);
  r.marks = [...document.querySelectorAll('#backdrop mark')].map((m) => m.textContent);
  r.explain = document.querySelector('#findings li[data-code="SN201"] pre.explain')?.textContent ?? '';
  refresh();
  r.diff = $('diff').textContent;
  applyFix();
  r.fixed_text = editor.value;
  r.findings_after_fix = [...document.querySelectorAll('#findings li')].map((li) => li.dataset.code);
  drawBoth(1.7);
  r.left_error = $('left-error').textContent;
  r.right_error = $('right-error').textContent;
  r.difference = difference();
  r.stats = $('stats').textContent;
  // A parse error, then a pass glsl-lang reads and WebGL2 rejects (`sample` is reserved).
  type('void mainImage(out vec4 o, in vec2 u)\n{\n    o = vec4(1.0) +;\n}\n');
  r.parse_error = $('error').textContent;
  r.parse_error_marks = document.querySelectorAll('#backdrop mark.error').length;
  type('void mainImage(out vec4 o, in vec2 u)\n{\n    float sample = 0.5;\n    o = vec4(sample);\n}\n');
  refresh();
  r.compile_error = $('left-error').textContent;
  r.compile_error_parse = $('error').textContent;
  // The Common tab: the fixture's functions there, its mainImage in the Image tab; the
  // findings point into the Common tab and both renders compile the two together.
  const cut = fixture.indexOf('void mainImage');
  switchTab('common');
  type(fixture.slice(0, cut));
  switchTab('image');
  type(fixture.slice(cut));
  refresh();
  r.common_positions = [...document.querySelectorAll('#findings li .pos')].map((e) => e.textContent);
  r.common_left_error = $('left-error').textContent;
  drawBoth(1.7);
  r.common_difference = difference();
  switchTab('common');
  type('');
  switchTab('image');
  // Back to the fixture, fixed, for the screenshot's sake.
  type(fixture);
  refresh();
  applyFix();
  await fetch('/done', { method: 'POST', body: JSON.stringify(r) });
}

async function main() {
  const params = new URLSearchParams(location.search);
  try {
    tool = await SdfNormals.load('sdf_normals.wasm');
  } catch (e) {
    $('status').textContent = `cannot load sdf_normals.wasm: ${e.message}`;
    if (params.has('selftest')) await fetch('/done', { method: 'POST', body: JSON.stringify({ error: `${e.message}` }) });
    return;
  }
  $('status').textContent = 'check, fix and emit run here, in WebAssembly';
  const fixture = await (await fetch('quickstart.glsl')).text();
  editor.value = fixture;
  changed();
  refresh();
  if (params.has('time')) state.pausedAt = Number(params.get('time'));
  requestAnimationFrame(loop);
  if (params.has('selftest')) {
    try {
      await selftest(fixture);
    } catch (e) {
      await fetch('/done', { method: 'POST', body: JSON.stringify({ error: `${e.message}\n${e.stack}` }) });
    }
  }
}

main();
