# colcon reads this file from the directory it runs in (colcon-defaults, pinned in
# requirements-colcon.txt, merges it over ~/.colcon/defaults.yaml).
# The repository root is itself a package, and colcon does not descend into a
# package folder, so name the interfaces package beside it for every verb.
build:
  base-paths: [".", "interfaces"]
test:
  base-paths: [".", "interfaces"]
  return-code-on-test-failure: true
list:
  base-paths: [".", "interfaces"]
info:
  base-paths: [".", "interfaces"]
graph:
  base-paths: [".", "interfaces"]
