status: done
fingerprint: cfa5c95767ea46ef2168654be89bd85960e11755b812f77b1e45441a867f5244
parameters: 166656
train_seconds: 0
eval_seconds: 1031.242250975
