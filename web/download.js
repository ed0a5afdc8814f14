// Saves a file from the page: a URL (a canvas's data URL), or text.
export function downloadUrl(name, href) {
  const a = document.createElement('a');
  a.href = href;
  a.download = name;
  a.click();
}

export function downloadText(name, type, text) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  downloadUrl(name, url);
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}
