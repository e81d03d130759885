-- A helper by the naming rule: never loaded when a directory is searched.
error("tests/scenarios/runner/_boom.lua must not be loaded")
