status: done
fingerprint: 31ead55b97aaee36c176fce12bc6f2b99749540e13298dc561bf3fb34570e2ae
parameters: 171456
train_seconds: 0
eval_seconds: 1019.324364203
