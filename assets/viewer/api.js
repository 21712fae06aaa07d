// uav-planner viewer: the API calls (loaded before app.js, which uses them).
// With --api-key the viewer asks for the key once, keeps it in sessionStorage and
// sends it on every API call, events included (fetch streaming, not EventSource,
// which cannot send headers). Text for the page is never parsed as HTML.
"use strict";

const KEY_ITEM = "uav-planner.api-key";
// Every plot's Plotly config: no cloud button (Plotly 4 shows "send to cloud" by
// default), no logo linking out; the page works offline.
const PLOT_CONFIG = Object.freeze({ responsive: true, displaylogo: false, showSendToCloud: false,
  showEditInChartStudio: false, modeBarButtonsToRemove: ["sendChartToCloud", "sendDataToCloud"] });
let keyPrompt = null;

function withKey(headers = {}) {
  const key = sessionStorage.getItem(KEY_ITEM);
  return key ? Object.assign({}, headers, { authorization: `Bearer ${key}` }) : headers;
}

// Shows the key form (once for every call waiting on it); resolves when a key is entered.
function askForKey(message) {
  if (!keyPrompt) {
    keyPrompt = new Promise((resolve) => {
      const form = document.getElementById("key-form");
      document.getElementById("key-status").textContent = message;
      form.hidden = false;
      document.getElementById("api-key").focus();
      form.addEventListener("submit", (ev) => {
        ev.preventDefault();
        sessionStorage.setItem(KEY_ITEM, document.getElementById("api-key").value.trim());
        document.getElementById("api-key").value = "";
        form.hidden = true;
        keyPrompt = null;
        resolve();
      }, { once: true });
    });
  }
  return keyPrompt;
}

// fetch with the API key; on 401 asks for a key and tries again.
async function keyedFetch(path, options = {}) {
  for (;;) {
    const used = sessionStorage.getItem(KEY_ITEM);
    const res = await fetch(path, Object.assign({}, options, { headers: withKey(options.headers) }));
    if (res.status !== 401) return res;
    if (sessionStorage.getItem(KEY_ITEM) !== used) continue; // a key came in meanwhile
    await askForKey(used ? "the API key was refused; enter another" : "this server needs an API key");
  }
}

// Text for Plotly, which reads `<b>`, `<a>`, `&lt;` in labels: shown literally.
function plotText(s) {
  return String(s).replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;");
}

function el(tag, text, attrs = {}) {
  const e = document.createElement(tag);
  if (text !== undefined && text !== null) e.textContent = String(text);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  return e;
}

function jobPath(id, rest = "") {
  return `/v1/jobs/${encodeURIComponent(id)}${rest}`;
}

async function api(path, options = {}) {
  const res = await keyedFetch(path, options);
  const type = res.headers.get("content-type") || "";
  const body = type.includes("json") ? await res.json() : await res.text();
  if (!res.ok) {
    const detail = body && body.detail ? `${body.title}: ${body.detail}` : `${res.status} ${res.statusText}`;
    const error = new Error(detail + (body && body.field ? ` (field ${body.field})` : ""));
    if (body && typeof body === "object") error.problem = body; // its field goes beside its control
    throw error;
  }
  return body;
}

// Reads a server-sent event stream with fetch (so the API key goes along) and
// calls on(type, data) for each event, until the stream ends or is aborted. With
// `seen`, sends seen.lastId as Last-Event-ID and keeps the stream's id and retry
// in it. A refused request throws an Error with .status and .retryAfter (ms).
async function readEvents(path, signal, on, seen = {}) {
  const headers = { accept: "text/event-stream" };
  if (seen.lastId) headers["last-event-id"] = seen.lastId;
  const res = await keyedFetch(path, { signal, headers });
  if (!res.ok) {
    throw Object.assign(new Error(`events: ${res.status}`), { status: res.status, retryAfter: retryAfterMs(res) });
  }
  const reader = res.body.pipeThrough(new TextDecoderStream()).getReader();
  let buffer = "";
  for (;;) {
    const { value, done } = await reader.read();
    if (done) return;
    buffer += value.replace(/\r\n/g, "\n");
    let end;
    while ((end = buffer.indexOf("\n\n")) >= 0) {
      const block = buffer.slice(0, end);
      buffer = buffer.slice(end + 2);
      let type = "message";
      const data = [];
      for (const line of block.split("\n")) {
        if (line === "" || line.startsWith(":")) continue;
        const colon = line.indexOf(":");
        const field = colon < 0 ? line : line.slice(0, colon);
        const v = colon < 0 ? "" : line.slice(colon + 1).replace(/^ /, "");
        if (field === "event") type = v;
        if (field === "data") data.push(v);
        if (field === "id" && !v.includes("\0")) seen.lastId = v;
        if (field === "retry" && /^[0-9]+$/.test(v)) seen.retry = Number(v);
      }
      if (data.length) on(type, data.join("\n"));
    }
  }
}

// A Retry-After header in milliseconds (seconds or an HTTP date), or null.
function retryAfterMs(res) {
  const v = res.headers.get("retry-after");
  if (!v) return null;
  if (/^[0-9]+$/.test(v.trim())) return 1000 * Number(v);
  const at = Date.parse(v);
  return Number.isNaN(at) ? null : Math.max(0, at - Date.now());
}

// The longest wait between two reconnects, and the first when the server named none.
const RECONNECT_MAX_MS = 10000;
const RECONNECT_FIRST_MS = 500;

// Follows a job's event stream until finished() says its final event came or the
// signal is aborted (the job is left): when the stream breaks or ends before that,
// reconnects after a back-off (the server's retry:, else 0.5 s, doubling to 10 s;
// a 429 or 503 waits its Retry-After), sending Last-Event-ID so that the server
// sends only what this page has not seen; onWait(ms) is told before each wait.
// A refusal other than 429 and 5xx (e.g. 404: the job is gone) is thrown.
async function followEvents(path, signal, on, finished, onWait) {
  const seen = {};
  let failures = 0;
  while (!signal.aborted && !finished()) {
    let wait = null;
    try {
      await readEvents(path, signal, (type, data) => { failures = 0; on(type, data); }, seen);
    } catch (e) {
      if (signal.aborted || finished()) return;
      if (e.status && e.status !== 429 && e.status < 500) throw e;
      wait = e.retryAfter;
    }
    if (signal.aborted || finished()) return;
    const backoff = Math.min(RECONNECT_MAX_MS, (seen.retry || RECONNECT_FIRST_MS) * 2 ** failures);
    failures++;
    wait = wait === null || wait === undefined ? backoff : Math.max(wait, 0);
    onWait(wait);
    await new Promise((resolve) => {
      const timer = setTimeout(resolve, wait);
      signal.addEventListener("abort", () => { clearTimeout(timer); resolve(); }, { once: true });
    });
  }
}
