// The public HTTP API, as the page uses it: JSON in and out, problem+json errors
// turned into an Error whose message is the server's `detail`.

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.status = status;
    this.problem = problem;
  }
}

async function reply(response) {
  const text = await response.text();
  let body = null;
  try { body = text ? JSON.parse(text) : null; } catch { body = { detail: text }; }
  if (!response.ok) {
    const problem = body && typeof body === "object" ? body : { detail: String(body) };
    if (Array.isArray(problem.detail)) {
      problem.detail = problem.detail.map((e) => `${(e.loc || []).join(".")}: ${e.msg}`).join("; ");
    }
    throw new ApiError(response.status, problem);
  }
  return body;
}

export async function get(path) {
  return reply(await fetch(path, { headers: { accept: "application/json" } }));
}

export async function post(path, body) {
  return reply(await fetch(path, {
    method: "POST",
    headers: { "content-type": "application/json", accept: "application/json" },
    body: JSON.stringify(body),
  }));
}

export async function postText(path, text, name) {
  // A map file goes up as multipart: the server takes no text/plain writes (a
  // cross-site form can send those).
  const form = new FormData();
  form.append("file", new Blob([text], { type: "text/plain" }), name || "map.txt");
  const query = name ? `?name=${encodeURIComponent(name)}` : "";
  return reply(await fetch(path + query, {
    method: "POST", headers: { accept: "application/json" }, body: form,
  }));
}
