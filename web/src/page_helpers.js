// What every part of the page uses to build its elements and to ask the server.

// <tag attributes>children</tag>; "text" sets the text, "onEVENT" adds a listener.
export function element(tag, attributes = {}, children = []) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attributes)) {
    if (k === "text") e.textContent = v;
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

// The JSON answer of a GET (or, with `body`, a POST of it as JSON); an error answer throws its
// message.
export async function getJSON(url, body = undefined) {
  const options = body === undefined ? {cache: "no-store"}
    : {cache: "no-store", method: "POST", headers: {"Content-Type": "application/json"}, body: JSON.stringify(body)};
  const response = await fetch(url, options);
  const answer = await response.json();
  if (!response.ok) throw new Error(answer.error || `${response.status}`);
  return answer;
}
