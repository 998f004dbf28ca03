// Sort a table.sortable by the clicked header: numbers by their data-v value, text otherwise.
document.querySelectorAll("table.sortable th").forEach(function (th) {
  th.addEventListener("click", function () {
    var table = th.closest("table"), body = table.tBodies[0];
    if (!body) { return; }
    var col = Array.prototype.indexOf.call(th.parentNode.children, th);
    var asc = th.getAttribute("aria-sort") !== "ascending";
    table.querySelectorAll("th").forEach(function (h) { h.removeAttribute("aria-sort"); });
    th.setAttribute("aria-sort", asc ? "ascending" : "descending");
    var key = function (tr) {
      var td = tr.children[col];
      if (!td) { return ""; }
      var v = td.getAttribute("data-v");
      return (v !== null && v !== "" && !isNaN(parseFloat(v))) ? parseFloat(v) : td.textContent.trim().toLowerCase();
    };
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (a, b) {
      var x = key(a), y = key(b), c;
      if (typeof x === "number" && typeof y === "number") { c = x - y; }
      else { c = String(x) < String(y) ? -1 : (String(x) > String(y) ? 1 : 0); }
      return asc ? c : -c;
    });
    rows.forEach(function (r) { body.appendChild(r); });
  });
});
