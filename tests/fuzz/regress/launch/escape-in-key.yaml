nodes: [{name: a, exec: /bin/true}]
"col\e[2Jour": red
