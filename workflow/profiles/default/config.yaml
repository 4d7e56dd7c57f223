# Local runs, picked up automatically as the workflow profile (snakemake looks for profiles/default
# beside the Snakefile: profiles/ at the top level links here). Command-line flags win.
printshellcmds: false   # the failed job's log, not its command, is what a user needs first
rerun-incomplete: true
keep-going: false
show-failed-logs: true
default-resources:
  mem_mb: 2000
