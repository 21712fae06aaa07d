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
// calls on(type, data) for each event, until the stream ends or is aborted.
async function readEvents(path, signal, on) {
  const res = await keyedFetch(path, { signal, headers: { accept: "text/event-stream" } });
  if (!res.ok) throw new Error(`events: ${res.status}`);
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
      }
      if (data.length) on(type, data.join("\n"));
    }
  }
}
