deployment: unknown_task
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    tasks: {update: {rate_hz: 50}}
    ports: {command: /c, measurement: /m}
# expect: {file}:5:31: error: components.plant.tasks.update: expected a task of ocp.demo.FirstOrderPlant (step), found the unknown task 'update'
