deployment: rate_on_message_task
components:
  setpoint: {type: ocp.demo.SetPoint, tasks: {step: {rate_hz: 10}}, ports: {setpoint: /s}}
  stats:
    type: ocp.demo.SignalStats
    tasks: {update: {rate_hz: 10}}
    ports: {in: /s, stats: /o}
# expect: {file}:6:31: error: components.stats.tasks.update: expected no rate (the task runs when its input 'in' receives a sample), found rate_hz 10
