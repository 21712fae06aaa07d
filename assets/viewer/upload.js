// uav-planner viewer: a DEM upload streamed from disk, with a progress bar, a
// cancel button and the refusal's reason beside the control (loaded after api.js,
// before app.js, which calls uploadFile). XMLHttpRequest.send(file) reads the File
// as it goes and reports upload progress; fetch with a streamed body needs HTTP/2
// in Chromium, and fetch with the file itself reports no progress.
"use strict";

let uploading = null; // the XMLHttpRequest in flight

// The error of a refused upload: the problem's title and detail (and its field and
// Retry-After), as api() words them; .problem is the server's problem.
function uploadProblem(xhr) {
  let body = null;
  try { body = JSON.parse(xhr.responseText); } catch (_) { /* not JSON */ }
  let text = body && body.detail ? `${body.title}: ${body.detail}` : `${xhr.status} ${xhr.statusText}`;
  if (body && body.field) text += ` (field ${body.field})`;
  const retry = xhr.getResponseHeader("retry-after");
  if (retry) text += ` (try again in ${retry} s)`;
  const e = new Error(text);
  e.refused = true;
  if (body && typeof body === "object") e.problem = body;
  return e;
}

// One POST of the file: resolves with the XMLHttpRequest once answered; rejects on
// a broken connection, and with an AbortError when canceled.
function postFile(path, file, onProgress) {
  return new Promise((resolve, reject) => {
    const xhr = new XMLHttpRequest();
    uploading = xhr;
    xhr.open("POST", path);
    const headers = withKey({ "content-type": "application/octet-stream" });
    for (const [k, v] of Object.entries(headers)) xhr.setRequestHeader(k, v);
    xhr.upload.onprogress = (ev) => { if (ev.lengthComputable && ev.total > 0) onProgress(ev.loaded / ev.total); };
    xhr.onload = () => resolve(xhr);
    xhr.onerror = () => reject(new Error("the upload broke off (the connection failed)"));
    xhr.onabort = () => reject(Object.assign(new Error("upload canceled"), { name: "AbortError" }));
    xhr.send(file);
  }).finally(() => { uploading = null; });
}

// Uploads `file` to `path` (POST /v1/terrains?...), showing its progress; the
// API key as every call sends it (asked for on a 401, then sent again). Resolves
// with the new terrain, or null when canceled or refused (the reason is shown
// beside the control).
async function uploadFile(path, file) {
  const box = document.getElementById("upload-box");
  const bar = document.getElementById("upload-progress");
  const status = document.getElementById("upload-status");
  status.classList.remove("error");
  status.textContent = `uploading ${file.name} (${(file.size / 1e6).toFixed(1)} MB)…`;
  bar.value = 0;
  box.hidden = false;
  try {
    for (;;) {
      const used = sessionStorage.getItem(KEY_ITEM);
      const xhr = await postFile(path, file, (f) => { bar.value = f; });
      if (xhr.status === 401 && sessionStorage.getItem(KEY_ITEM) === used) {
        await askForKey(used ? "the API key was refused; enter another" : "this server needs an API key");
        continue;
      }
      if (xhr.status === 401) continue; // a key came in meanwhile
      if (xhr.status < 200 || xhr.status >= 300) throw uploadProblem(xhr);
      bar.value = 1;
      status.textContent = `uploaded ${file.name}`;
      return JSON.parse(xhr.responseText);
    }
  } catch (e) {
    const canceled = e.name === "AbortError";
    status.classList.toggle("error", !canceled);
    status.textContent = canceled ? `upload of ${file.name} canceled`
      : `upload ${e.refused ? "refused" : "failed"}: ${e.message}`;
    return null;
  } finally {
    box.hidden = true;
  }
}

document.getElementById("upload-cancel").addEventListener("click", () => { if (uploading) uploading.abort(); });
