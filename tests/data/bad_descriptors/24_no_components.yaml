deployment: no_components
clock: {tick_hz: 100}
# expect: {file}:1:1: error: components: expected a map of component instances, found nothing
