$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Top level of the commaware configuration. Each stage's section is validated by
  its own schema, workflow/schemas/stage_<stage>.schema.yaml.
type: object
properties:
  stages:
    type: array
    description: stages to run (the channel stage always runs; the others are ch3-ch6)
    items: {enum: [channel, router, fixed_path, site_visit, clustering, plans]}
    default: [channel, router, fixed_path, site_visit, clustering, plans]
  report:
    type: object
    properties:
      title: {type: string, default: "commaware — reproduction report"}
    default: {}
  channel:
    type: object
required: [channel]
