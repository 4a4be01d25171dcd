,o
# expect: {file}:1:1: error: expected valid YAML, found a syntax error (a token the parser cannot take here, e.g. a ',' outside [ ] or { })
