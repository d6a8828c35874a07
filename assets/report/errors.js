// Records every error of the page (uncaught exceptions, rejected promises,
// console.error and console.warn) into the element #page-errors, so that a
// reader sees them and a headless browser's --dump-dom reports them
// (tests/report.rs). Runs first, before anything else on the page.
(function () {
  'use strict';
  var errors = [];
  function show() {
    var el = document.getElementById('page-errors');
    if (!el) { return; }
    el.setAttribute('data-count', String(errors.length));
    el.textContent = errors.join('\n');
    el.hidden = errors.length === 0;
  }
  function record(message) {
    errors.push(String(message));
    show();
  }
  window.addEventListener('error', function (ev) {
    if (ev.target && ev.target !== window && ev.target.tagName) {
      record('resource failed: <' + ev.target.tagName.toLowerCase() + '>');
    } else {
      record('uncaught: ' + ev.message + ' (' + ev.filename + ':' + ev.lineno + ')');
    }
  }, true);
  window.addEventListener('unhandledrejection', function (ev) {
    record('unhandled rejection: ' + ev.reason);
  });
  ['error', 'warn'].forEach(function (level) {
    var original = console[level];
    console[level] = function () {
      record('console.' + level + ': ' + Array.prototype.join.call(arguments, ' '));
      return original.apply(console, arguments);
    };
  });
  document.addEventListener('DOMContentLoaded', show);
  window.spiderPageErrors = errors;
})();
