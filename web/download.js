// Saves a file from the page: a URL (a canvas's data URL), a Blob, or text.
export function downloadUrl(name, href) {
  const a = document.createElement('a');
  a.href = href;
  a.download = name;
  a.click();
}

export function downloadBlob(name, blob) {
  const url = URL.createObjectURL(blob);
  downloadUrl(name, url);
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

export function downloadText(name, type, text) {
  downloadBlob(name, new Blob([text], { type }));
}
