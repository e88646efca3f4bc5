# colcon defaults for this workspace: the packages live in ../src (not duplicated here).
# Used by `make build` through COLCON_DEFAULTS_FILE; by hand:
#   COLCON_DEFAULTS_FILE=$PWD/colcon_defaults.yaml colcon build
build:
  base-paths: ["../src"]
  event-handlers: ["console_cohesion-", "status-", "desktop_notification-"]
test:
  base-paths: ["../src"]
