// A tiny DOM builder: el("div", { class: "x", "data-param": "k_p" }, child, "text").

type Attributes = Record<string, string | number | boolean | null | undefined>;
type Child = Node | string | null | undefined | false;

export function el<K extends keyof HTMLElementTagNameMap>(
  tag: K,
  attributes: Attributes = {},
  ...children: Child[]
): HTMLElementTagNameMap[K] {
  const element = document.createElement(tag);
  for (const [name, value] of Object.entries(attributes)) {
    if (value === null || value === undefined || value === false) continue;
    element.setAttribute(name, value === true ? "" : String(value));
  }
  for (const child of children) {
    if (child === null || child === undefined || child === false) continue;
    element.append(typeof child === "string" ? document.createTextNode(child) : child);
  }
  return element;
}

let idCounter = 0;
export function uniqueId(prefix: string): string {
  idCounter += 1;
  return `${prefix}-${idCounter}`;
}

/** Offer `content` as a file download named `fileName`. */
export function download(fileName: string, content: Blob | string, mimeType = "text/plain"): void {
  const blob = typeof content === "string" ? new Blob([content], { type: mimeType }) : content;
  const url = URL.createObjectURL(blob);
  const link = el("a", { href: url, download: fileName });
  document.body.append(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

// Writes that skip equal values: an equal assignment still replaces the text node (or re-sets the
// attribute), which invalidates style and layout; the live paths (drags) call these many times a second.

/** Set an element's text content only when it differs. */
export function setText(element: HTMLElement, text: string): void {
  if (element.textContent === text) return;
  // a lone text node keeps its place (textContent would replace it: a node removed and one inserted)
  const only = element.firstChild;
  if (only !== null && only === element.lastChild && only.nodeType === Node.TEXT_NODE && text !== "") {
    only.nodeValue = text;
  } else {
    element.textContent = text;
  }
}

/** Set `hidden` only when it differs. */
export function setHidden(element: HTMLElement, hidden: boolean): void {
  if (element.hidden !== hidden) element.hidden = hidden;
}

/** Set an attribute only when it differs. */
export function setAttr(element: Element, name: string, value: string): void {
  if (element.getAttribute(name) !== value) element.setAttribute(name, value);
}

/** Set a property (`value`, `checked`, `disabled` …) only when it differs. */
export function setProp<E extends HTMLElement, K extends keyof E>(element: E, key: K, value: E[K]): void {
  if (element[key] !== value) element[key] = value;
}
