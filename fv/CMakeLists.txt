# fv
