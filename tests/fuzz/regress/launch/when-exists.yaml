vars:
  robot: g1
nodes:
  - name: keep
    exec: /bin/true
    when_exists: "${RUN}"
  - name: drop
    exec: /bin/true
    when_exists: "${DATA}/robots/${robot}"
