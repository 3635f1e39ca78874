// index.html of a batch: a click on a column's head sorts the table by it (numbers by data-v when
// given), again: reversed. Inline in the page, allowed by its hash (cmake/EmbedWeb.cmake).
document.querySelectorAll('table.sortable').forEach(function (table) {
  table.querySelectorAll('th').forEach(function (th, col) {
    th.addEventListener('click', function () {
      var body = table.tBodies[0], rows = Array.prototype.slice.call(body.rows);
      var up = th.dataset.dir !== 'up'; th.dataset.dir = up ? 'up' : 'down';
      var key = function (r) { var c = r.cells[col]; var v = c.dataset.v;
        return v !== undefined && v !== '' && !isNaN(Number(v)) ? Number(v) : c.textContent; };
      rows.sort(function (a, b) { var x = key(a), y = key(b);
        var d = (typeof x === 'number' && typeof y === 'number') ? x - y : String(x).localeCompare(String(y));
        return up ? d : -d; });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
