# Parameters of the whole pipeline, one section per concern (DVC tracks each stage's section).
# Profiles: see README ("Profiles"). Every key is validated; an unknown key is an error.
runtime: {}
data: {}
slam: {}
gndnet: {}
dslr: {}
ae: {}
navigation: {}
