extends: no_such_base.yaml
deployment: extends_missing
# expect: {file}:1:10: error: extends: expected the path of a base descriptor (relative to this file), found 'no_such_base.yaml', which does not exist
